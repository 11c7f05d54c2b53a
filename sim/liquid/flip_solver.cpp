#include "sim/liquid/flip_solver.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "engine/parallel.h"

namespace eddy {
namespace {

// The fraction of a triangle where a linear function with corner values a, b, c is negative.
float triangleInside(float a, float b, float c) {
  const int negative = int(a < 0.0f) + int(b < 0.0f) + int(c < 0.0f);
  if (negative == 0) return 0.0f;
  if (negative == 3) return 1.0f;
  // Rotate so that `a` is the corner on its own side.
  if (negative == 1) {
    if (b < 0.0f) std::swap(a, b);
    if (c < 0.0f) std::swap(a, c);
    return a * a / ((a - b) * (a - c));
  }
  if (b >= 0.0f) std::swap(a, b);
  if (c >= 0.0f) std::swap(a, c);
  return 1.0f - a * a / ((a - b) * (a - c));
}

// The fraction of a square where the bilinear-ish function through its corners (in cyclic order) is
// negative: four triangles about the centre, which takes the corners' mean.
float squareInside(float a, float b, float c, float d) {
  const float m = 0.25f * (a + b + c + d);
  return 0.25f * (triangleInside(a, b, m) + triangleInside(b, c, m) + triangleInside(c, d, m) +
                  triangleInside(d, a, m));
}

constexpr int kExtrapolationLayers = 4;

// The trilinear stencil of lattice coordinates q on a lattice of n points per axis: the lower corner i0
// and the fractions f, q clamped just inside the lattice so that i0 + 1 is a point.
void locate(const glm::vec3& q, const int n[3], int i0[3], float f[3]) {
  for (int a = 0; a < 3; ++a) {
    const float c = std::clamp(q[a], 0.0f, float(n[a] - 1) - 1e-4f);
    i0[a] = int(std::floor(c));
    f[a] = c - float(i0[a]);
  }
}

}  // namespace

void FlipSolver::setDomain(const LiquidDomain& domain, const std::function<float(const glm::vec3&)>& solid,
                           SolidVelocity solidVelocity) {
  domain_ = domain;
  solidVelocity_ = solid ? std::move(solidVelocity) : SolidVelocity{};
  const int nx = domain.nx, ny = domain.ny, nz = domain.nz;
  const std::size_t cx = std::size_t(nx) + 1, cy = std::size_t(ny) + 1, cz = std::size_t(nz) + 1;
  corner_.assign(cx * cy * cz, 1e30f);
  if (solid) {
    parallel::forEach(0, cz, [&](std::size_t k) {
      for (std::size_t j = 0; j < cy; ++j)
        for (std::size_t i = 0; i < cx; ++i)
          corner_[i + cx * (j + cy * k)] =
              solid(domain.min + domain.h * glm::vec3(float(i), float(j), float(k)));
    });
  }
  auto corner = [&](int i, int j, int k) { return corner_[std::size_t(i) + cx * (std::size_t(j) + cy * k)]; };
  for (int a = 0; a < 3; ++a) {
    const int fx = nx + (a == 0), fy = ny + (a == 1), fz = nz + (a == 2);
    const std::size_t count = std::size_t(fx) * fy * fz;
    open_[a].assign(count, 0.0f);
    vel_[a].assign(count, 0.0f);
    old_[a].assign(count, 0.0f);
    weight_[a].assign(count, 0.0f);
    valid_[a].assign(count, 0);
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const int ia[3] = {i, j, k};
          const int n[3] = {nx, ny, nz};
          float& open = open_[a][std::size_t(i) + std::size_t(fx) * (std::size_t(j) + std::size_t(fy) * k)];
          if (ia[a] == 0 || ia[a] == n[a]) {
            open = 0.0f;  // the box's walls
            continue;
          }
          // The face's corners, in cyclic order over its two other axes.
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          int p[4][3];
          const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
          for (int q = 0; q < 4; ++q) {
            p[q][a] = ia[a];
            p[q][b] = ia[b] + db[q];
            p[q][c] = ia[c] + dc[q];
          }
          open = 1.0f - squareInside(corner(p[0][0], p[0][1], p[0][2]), corner(p[1][0], p[1][1], p[1][2]),
                                     corner(p[2][0], p[2][1], p[2][2]), corner(p[3][0], p[3][1], p[3][2]));
          if (open < 1e-3f) open = 0.0f;
        }
    });
  }
  const std::size_t cells = domain.cells();
  solidCentre_.assign(cells, 1e30f);
  if (solid) {
    parallel::forEach(0, std::size_t(nz), [&](std::size_t k) {
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
          solidCentre_[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)] =
              solid(domain.cellCentre(i, j, int(k)));
    });
  }
  hasBodies_ = bool(solid);
  // The moving solids' velocity on the faces within two cells of a body (elsewhere it is never read).
  for (int a = 0; a < 3; ++a) {
    const int fx = nx + (a == 0), fy = ny + (a == 1), fz = nz + (a == 2);
    solidVel_[a].assign(solidVelocity_ ? std::size_t(fx) * fy * fz : 0, 0.0f);
    if (!solidVelocity_) continue;
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const int ia[3] = {i, j, k}, n[3] = {nx, ny, nz};
          if (ia[a] == 0 || ia[a] == n[a]) continue;  // the box's walls are at rest
          glm::vec3 x = domain.min + domain.h * glm::vec3(float(i), float(j), float(k));
          for (int b = 0; b < 3; ++b)
            if (b != a) x[b] += 0.5f * domain.h;
          if (bodyDistance(x) > 2.0f * domain.h) continue;
          solidVel_[a][std::size_t(i) + std::size_t(fx) * (std::size_t(j) + std::size_t(fy) * k)] =
              solidVelocity_(x)[a];
        }
    });
  }
  // Each cell's open part: the mean of its faces' open fractions (at least a quarter, so that a sliver's
  // share stays bounded); the box's own walls close faces without cutting the cell.
  cellOpen_.assign(cells, 1.0f);
  parallel::forEach(0, std::size_t(nz), [&](std::size_t kk) {
    const int k = int(kk);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int ijk[3] = {i, j, k}, n[3] = {nx, ny, nz};
        bool boundary = false;
        float open = 0.0f;
        for (int a = 0; a < 3; ++a) {
          const std::size_t fx = std::size_t(nx + (a == 0)), fy = std::size_t(ny + (a == 1));
          const std::size_t lo = std::size_t(i) + fx * (std::size_t(j) + fy * std::size_t(k));
          const std::size_t step = a == 0 ? 1 : a == 1 ? fx : fx * fy;
          open += open_[a][lo] + open_[a][lo + step];
          boundary = boundary || ijk[a] == 0 || ijk[a] + 1 == n[a];
        }
        cellOpen_[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * std::size_t(k))] =
            boundary ? 1.0f : std::max(open / 6.0f, 0.25f);
      }
  });
  phi_.assign(cells, 1.0f);
  kappa_.assign(cells, 0.0f);
  pressure_.assign(cells, 0.0f);
  row_.assign(cells, -1);
}

float FlipSolver::bodyDistance(const glm::vec3& x) const {
  const float h = domain_.h;
  const glm::vec3 q = (x - domain_.min) / h;
  const int n[3] = {domain_.nx, domain_.ny, domain_.nz};
  int i0[3];
  float f[3];
  for (int a = 0; a < 3; ++a) {
    const float c = std::clamp(q[a], 0.0f, float(n[a]));
    i0[a] = std::min(int(std::floor(c)), n[a] - 1);
    f[a] = c - float(i0[a]);
  }
  const std::size_t cx = std::size_t(n[0]) + 1, cy = std::size_t(n[1]) + 1;
  float v = 0.0f;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const float w = (dx ? f[0] : 1.0f - f[0]) * (dy ? f[1] : 1.0f - f[1]) * (dz ? f[2] : 1.0f - f[2]);
        v += w *
             corner_[std::size_t(i0[0] + dx) + cx * (std::size_t(i0[1] + dy) + cy * std::size_t(i0[2] + dz))];
      }
  return v;
}

float FlipSolver::solidDistance(const glm::vec3& x) const {
  const glm::vec3 lo = x - domain_.min, hi = domain_.max() - x;
  const float box = std::min({lo.x, lo.y, lo.z, hi.x, hi.y, hi.z});
  return std::min(hasBodies_ ? bodyDistance(x) : 1e30f, box);
}

namespace {
// The trilinear stencil of component a's faces at x, clamped into the face lattice: the lower corner's
// index, the strides to its neighbours (0 along an axis of one face) and the fractions.
struct FaceStencil {
  std::size_t base, ox, oy, oz;
  float f[3];
  float lerp(const std::vector<float>& v) const {
    const float* p = v.data() + base;
    const float c00 = p[0] + f[0] * (p[ox] - p[0]);
    const float c10 = p[oy] + f[0] * (p[oy + ox] - p[oy]);
    const float c01 = p[oz] + f[0] * (p[oz + ox] - p[oz]);
    const float c11 = p[oz + oy] + f[0] * (p[oz + oy + ox] - p[oz + oy]);
    const float c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }
};

FaceStencil faceStencil(const LiquidDomain& d, int a, const glm::vec3& x) {
  const int n[3] = {d.nx + (a == 0), d.ny + (a == 1), d.nz + (a == 2)};
  int i0[3];
  FaceStencil s;
  for (int b = 0; b < 3; ++b) {
    const float q = (x[b] - d.min[b]) / d.h - (b == a ? 0.0f : 0.5f);
    const float c = std::clamp(q, 0.0f, float(n[b] - 1));
    i0[b] = std::min(int(std::floor(c)), std::max(n[b] - 2, 0));
    s.f[b] = n[b] > 1 ? c - float(i0[b]) : 0.0f;
  }
  const std::size_t sx = std::size_t(n[0]), sy = std::size_t(n[1]);
  s.ox = n[0] > 1;
  s.oy = (n[1] > 1) * sx;
  s.oz = (n[2] > 1) * sx * sy;
  s.base = std::size_t(i0[0]) + sx * (std::size_t(i0[1]) + sy * std::size_t(i0[2]));
  return s;
}
}  // namespace

glm::vec2 FlipSolver::samplePair(int a, const std::vector<float>& f0, const std::vector<float>& f1,
                                 const glm::vec3& x) const {
  const FaceStencil s = faceStencil(domain_, a, x);
  return {s.lerp(f0), s.lerp(f1)};
}

float FlipSolver::sample(int a, const std::vector<float>& field, const glm::vec3& x) const {
  return faceStencil(domain_, a, x).lerp(field);
}

glm::vec3 FlipSolver::sampleGradient(int a, const std::vector<float>& field, const glm::vec3& x) const {
  const float h = domain_.h;
  const int n[3] = {domain_.nx + (a == 0), domain_.ny + (a == 1), domain_.nz + (a == 2)};
  glm::vec3 q;
  for (int b = 0; b < 3; ++b) q[b] = (x[b] - domain_.min[b]) / h - (b == a ? 0.0f : 0.5f);
  int i0[3];
  float f[3];
  locate(q, n, i0, f);
  const std::size_t sx = std::size_t(n[0]), sy = std::size_t(n[1]);
  glm::vec3 g(0.0f);
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const float v =
            field[std::size_t(i0[0] + dx) + sx * (std::size_t(i0[1] + dy) + sy * std::size_t(i0[2] + dz))];
        const float wx = dx ? f[0] : 1.0f - f[0], wy = dy ? f[1] : 1.0f - f[1], wz = dz ? f[2] : 1.0f - f[2];
        const float sgx = dx ? 1.0f : -1.0f, sgy = dy ? 1.0f : -1.0f, sgz = dz ? 1.0f : -1.0f;
        g += v * glm::vec3(sgx * wy * wz, wx * sgy * wz, wx * wy * sgz);
      }
  return g / h;
}

glm::vec3 FlipSolver::velocity(const std::vector<float>* field, const glm::vec3& x) const {
  return {sample(0, field[0], x), sample(1, field[1], x), sample(2, field[2], x)};
}

void FlipSolver::sortBySlab(std::span<const glm::vec3> x) {
  const int nz = domain_.nz;
  slabStart_.assign(std::size_t(nz) + 1, 0);
  slabOf_.resize(x.size());
  for (std::size_t p = 0; p < x.size(); ++p) {
    const int k = std::clamp(int(std::floor((x[p].z - domain_.min.z) / domain_.h)), 0, nz - 1);
    slabOf_[p] = k;
    ++slabStart_[std::size_t(k) + 1];
  }
  for (int k = 0; k < nz; ++k) slabStart_[std::size_t(k) + 1] += slabStart_[std::size_t(k)];
  order_.resize(x.size());
  std::vector<std::uint32_t> next(slabStart_.begin(), slabStart_.end() - 1);
  for (std::size_t p = 0; p < x.size(); ++p) order_[next[std::size_t(slabOf_[p])]++] = std::uint32_t(p);
}

// f(k, begin, end) for the particles (order_[begin, end)) of each z-slab k of cells. A particle's trilinear
// stencil, on faces or on cell centres, reaches the slabs k-1..k+1 only, so slabs three apart never write
// the same values: the slabs of one residue mod 3 run in parallel, the three residues in turn, and every
// value's sum has the same order at any thread count.
template <typename F>
void FlipSolver::forSlabs(F&& f) const {
  const int nz = domain_.nz;
  for (int colour = 0; colour < 3; ++colour) {
    parallel::forEach(0, std::size_t((nz - colour + 2) / 3), [&](std::size_t s) {
      const int k = colour + 3 * int(s);
      if (k < nz) f(slabStart_[std::size_t(k)], slabStart_[std::size_t(k) + 1]);
    });
  }
}

// The curl of the projected field at the cell centres, by central differences of the cell-centred
// velocity (one-sided at the box's faces).
void FlipSolver::computeCurl() {
  const LiquidDomain& d = domain_;
  curl_.resize(d.cells());
  auto centre = [&](int a, int i, int j, int k) {
    i = std::clamp(i, 0, d.nx - 1);
    j = std::clamp(j, 0, d.ny - 1);
    k = std::clamp(k, 0, d.nz - 1);
    const std::size_t fx = std::size_t(d.nx + (a == 0)), fy = std::size_t(d.ny + (a == 1));
    const std::size_t lo = std::size_t(i) + fx * (std::size_t(j) + fy * std::size_t(k));
    const std::size_t step = a == 0 ? 1 : a == 1 ? fx : fx * fy;
    return 0.5f * (vel_[a][lo] + vel_[a][lo + step]);
  };
  parallel::forEach(0, std::size_t(d.nz), [&](std::size_t kk) {
    const int k = int(kk);
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i) {
        auto diff = [&](int a, int b) {  // d u_a / d x_b
          int lo[3] = {i, j, k}, hi[3] = {i, j, k};
          const int n[3] = {d.nx, d.ny, d.nz};
          lo[b] = std::max(lo[b] - 1, 0);
          hi[b] = std::min(hi[b] + 1, n[b] - 1);
          const int span = hi[b] - lo[b];
          if (span == 0) return 0.0f;
          return (centre(a, hi[0], hi[1], hi[2]) - centre(a, lo[0], lo[1], lo[2])) / (float(span) * d.h);
        };
        curl_[cell(i, j, k)] =
            glm::vec3(diff(2, 1) - diff(1, 2), diff(0, 2) - diff(2, 0), diff(1, 0) - diff(0, 1));
      }
  });
}

glm::vec3 FlipSolver::sampleCells(const std::vector<glm::vec3>& field, const glm::vec3& x) const {
  const LiquidDomain& d = domain_;
  const glm::vec3 q = (x - d.min) / d.h - glm::vec3(0.5f);
  const int n[3] = {d.nx, d.ny, d.nz};
  int i0[3];
  float f[3];
  locate(q, n, i0, f);
  glm::vec3 v(0.0f);
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const float w = (dx ? f[0] : 1.0f - f[0]) * (dy ? f[1] : 1.0f - f[1]) * (dz ? f[2] : 1.0f - f[2]);
        v += w * field[cell(i0[0] + dx, i0[1] + dy, i0[2] + dz)];
      }
  return v;
}

void FlipSolver::particlesToGrid(std::span<const glm::vec3> x, std::span<const glm::vec3> u,
                                 std::span<const glm::mat3> affine) {
  const bool apic = affine.size() == x.size() && !x.empty();
  const float h = domain_.h;
  sortBySlab(x);
  for (int a = 0; a < 3; ++a) {
    const int n[3] = {domain_.nx + (a == 0), domain_.ny + (a == 1), domain_.nz + (a == 2)};
    const std::size_t sx = std::size_t(n[0]), sy = std::size_t(n[1]);
    std::vector<float>& sum = old_[a];
    std::vector<float>& weight = weight_[a];
    std::fill(sum.begin(), sum.end(), 0.0f);
    std::fill(weight.begin(), weight.end(), 0.0f);
    forSlabs([&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t o = begin; o < end; ++o) {
        const std::uint32_t p = order_[o];
        // The component's faces sit on the cell boundaries along its own axis, at the centres across it.
        glm::vec3 q;
        for (int b = 0; b < 3; ++b) q[b] = (x[p][b] - domain_.min[b]) / h - (b == a ? 0.0f : 0.5f);
        int i0[3];
        float f[3];
        locate(q, n, i0, f);
        // APIC: the velocity component's gradient (du_a/dx_b = C[b][a]) times the face's offset from the
        // particle, h (corner - f) along each axis.
        const glm::vec3 c =
            apic ? h * glm::vec3(affine[p][0][a], affine[p][1][a], affine[p][2][a]) : glm::vec3(0.0f);
        for (int dz = 0; dz < 2; ++dz)
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) {
              const float w =
                  (dx ? f[0] : 1.0f - f[0]) * (dy ? f[1] : 1.0f - f[1]) * (dz ? f[2] : 1.0f - f[2]);
              const std::size_t id =
                  std::size_t(i0[0] + dx) + sx * (std::size_t(i0[1] + dy) + sy * std::size_t(i0[2] + dz));
              const float value =
                  u[p][a] + c.x * (float(dx) - f[0]) + c.y * (float(dy) - f[1]) + c.z * (float(dz) - f[2]);
              sum[id] += w * value;
              weight[id] += w;
            }
      }
    });
    std::vector<char>& valid = valid_[a];
    parallel::forRange(0, sum.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t id = b; id < e; ++id) {
        valid[id] = weight[id] > 1e-6f;
        sum[id] = valid[id] ? sum[id] / weight[id] : 0.0f;
      }
    });
    extrapolate(a, sum, valid, kExtrapolationLayers);
  }
}

void FlipSolver::extrapolate(int a, std::vector<float>& field, std::vector<char>& valid, int layers) {
  const int n[3] = {domain_.nx + (a == 0), domain_.ny + (a == 1), domain_.nz + (a == 2)};
  const std::size_t sx = std::size_t(n[0]), sy = std::size_t(n[1]);
  auto neighbours = [&](std::size_t id, auto&& f) {
    const int i = int(id % sx), j = int((id / sx) % sy), k = int(id / (sx * sy));
    if (i > 0) f(id - 1);
    if (i + 1 < n[0]) f(id + 1);
    if (j > 0) f(id - sx);
    if (j + 1 < n[1]) f(id + sx);
    if (k > 0) f(id - sx * sy);
    if (k + 1 < n[2]) f(id + sx * sy);
  };
  // Layer by layer, each unknown face next to a known one takes the mean of its known neighbours. Only the
  // front is visited: the first from a scan, each next from the faces the last one reached, in ascending
  // order (so the values do not depend on the thread count).
  std::vector<std::size_t>& front = extrapolationFront_;
  front.clear();
  std::vector<std::vector<std::size_t>>& planes = extrapolationPlanes_;
  planes.resize(std::size_t(n[2]));
  parallel::forEach(0, std::size_t(n[2]), [&](std::size_t kk) {
    const int k = int(kk);
    std::vector<std::size_t>& plane = planes[kk];
    plane.clear();
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const std::size_t id = std::size_t(i) + sx * (std::size_t(j) + sy * kk);
        if (valid[id]) continue;
        if ((i > 0 && valid[id - 1]) || (i + 1 < n[0] && valid[id + 1]) || (j > 0 && valid[id - sx]) ||
            (j + 1 < n[1] && valid[id + sx]) || (k > 0 && valid[id - sx * sy]) ||
            (k + 1 < n[2] && valid[id + sx * sy]))
          plane.push_back(id);
      }
  });
  for (const std::vector<std::size_t>& plane : planes) front.insert(front.end(), plane.begin(), plane.end());
  std::vector<float>& value = extrapolationValue_;
  std::vector<std::size_t>& next = extrapolationNext_;
  for (int layer = 0; layer < layers && !front.empty(); ++layer) {
    value.resize(front.size());
    parallel::forEach(
        0, front.size(),
        [&](std::size_t f) {
          float sum = 0.0f;
          int count = 0;
          neighbours(front[f], [&](std::size_t nb) {
            if (valid[nb]) {
              sum += field[nb];
              ++count;
            }
          });
          value[f] = count > 0 ? sum / float(count) : 0.0f;
        },
        1024);
    for (std::size_t f = 0; f < front.size(); ++f) {
      field[front[f]] = value[f];
      valid[front[f]] = 1;
    }
    if (layer + 1 == layers) break;
    next.clear();
    for (std::size_t id : front)
      neighbours(id, [&](std::size_t nb) {
        if (!valid[nb]) {
          valid[nb] = 2;  // queued (not known): 2 is not 1, and not 0, so it is queued once
          next.push_back(nb);
        }
      });
    std::sort(next.begin(), next.end());
    for (std::size_t id : next) valid[id] = 0;
    front.swap(next);
  }
}

// The particles' volume at each cell centre, by trilinear weights (m^3): fill_.
void FlipSolver::depositVolume(std::span<const glm::vec3> x, std::span<const float> vol) {
  const LiquidDomain& d = domain_;
  const float h = d.h;
  fill_.assign(d.cells(), 0.0f);
  sortBySlab(x);
  forSlabs([&](std::uint32_t begin, std::uint32_t end) {
    const int n[3] = {d.nx, d.ny, d.nz};
    for (std::uint32_t o = begin; o < end; ++o) {
      const std::uint32_t p = order_[o];
      const glm::vec3 q = (x[p] - d.min) / h - glm::vec3(0.5f);
      int i0[3];
      float f[3];
      locate(q, n, i0, f);
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const float w = (dx ? f[0] : 1.0f - f[0]) * (dy ? f[1] : 1.0f - f[1]) * (dz ? f[2] : 1.0f - f[2]);
            fill_[cell(i0[0] + dx, i0[1] + dy, i0[2] + dz)] += w * vol[p];
          }
    }
  });
}

void FlipSolver::classify(const UniformGrid<float>& surface, std::span<const glm::vec3> x,
                          std::span<const float> vol) {
  const LiquidDomain& d = domain_;
  parallel::forEach(0, std::size_t(d.nz), [&](std::size_t kk) {
    const int k = int(kk);
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i)
        phi_[cell(i, j, k)] = surface.empty() ? 1.0f : surface.sample(d.cellCentre(i, j, k));
  });
  if (!hasBodies_) return;
  // The surface stage carries the liquid on into the solids (so that it meets them square); for the
  // solve a cell whose centre lies inside a body is the wall's side of its cut faces, liquid only by the
  // test below.
  // Next to a body a cell is liquid when the particles fill at least half of its open part: the particles
  // keep a gap from the wall, and the SDF could open a film of air there, a free surface under water.
  depositVolume(x, vol);
  const float cellVolume = d.h * d.h * d.h;
  parallel::forRange(0, phi_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t c = b; c < e; ++c) {
      if (solidCentre_[c] < 0.0f) phi_[c] = std::max(phi_[c], 0.25f * d.h);
      if (solidCentre_[c] < 1.5f * d.h && fill_[c] >= 0.5f * cellVolume * cellOpen_[c])
        phi_[c] = std::min(phi_[c], -0.25f * d.h);
    }
  });
}

// kappa = div(grad phi / |grad phi|) at the cell centres by central differences, clamped to what the grid
// resolves (|kappa| <= 1/h). The SDF of a surface carried by particles has bumps of the particles' spacing,
// whose curvature is of order 1/h; a surface-tension force driven by them is noise at the grid scale (and
// parasitic currents). So the curvature is taken from the SDF smoothed by `passes` binomial [1 2 1] / 4
// filters per axis: that leaves a sphere's curvature nearly exact (the smoothing adds (h^2/4) lap(phi) per
// pass, a shift of the zero set by h^2 / (2R)) and damps the grid-scale bumps by a factor 4 per pass.
void FlipSolver::curvature(const FlipSettings& s) {
  const LiquidDomain& d = domain_;
  std::fill(kappa_.begin(), kappa_.end(), 0.0f);
  if (!(s.surfaceTension > 0.0f)) return;
  const float h = d.h, limit = 1.0f / h;
  smooth_ = phi_;
  std::vector<float>& tmp = smoothTmp_;
  tmp.resize(smooth_.size());
  const int n[3] = {d.nx, d.ny, d.nz};
  const std::size_t stride[3] = {1, std::size_t(d.nx), std::size_t(d.nx) * std::size_t(d.ny)};
  for (int pass = 0; pass < s.curvatureSmoothing; ++pass) {
    for (int a = 0; a < 3; ++a) {
      parallel::forEach(0, std::size_t(d.nz), [&](std::size_t kk) {
        const int k = int(kk);
        for (int j = 0; j < d.ny; ++j)
          for (int i = 0; i < d.nx; ++i) {
            const int ijk[3] = {i, j, k};
            const std::size_t c = cell(i, j, k);
            const std::size_t lo = ijk[a] > 0 ? c - stride[a] : c, hi = ijk[a] + 1 < n[a] ? c + stride[a] : c;
            tmp[c] = 0.25f * (smooth_[lo] + 2.0f * smooth_[c] + smooth_[hi]);
          }
      });
      smooth_.swap(tmp);
    }
  }
  auto phi = [&](int i, int j, int k) {
    return smooth_[cell(std::clamp(i, 0, d.nx - 1), std::clamp(j, 0, d.ny - 1), std::clamp(k, 0, d.nz - 1))];
  };
  parallel::forEach(0, std::size_t(d.nz), [&](std::size_t kk) {
    const int k = int(kk);
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i) {
        if (std::abs(phi_[cell(i, j, k)]) > 3.0f * h) continue;
        const float c = phi(i, j, k);
        const float px = (phi(i + 1, j, k) - phi(i - 1, j, k)) / (2 * h);
        const float py = (phi(i, j + 1, k) - phi(i, j - 1, k)) / (2 * h);
        const float pz = (phi(i, j, k + 1) - phi(i, j, k - 1)) / (2 * h);
        const float pxx = (phi(i + 1, j, k) - 2 * c + phi(i - 1, j, k)) / (h * h);
        const float pyy = (phi(i, j + 1, k) - 2 * c + phi(i, j - 1, k)) / (h * h);
        const float pzz = (phi(i, j, k + 1) - 2 * c + phi(i, j, k - 1)) / (h * h);
        const float pxy =
            (phi(i + 1, j + 1, k) - phi(i + 1, j - 1, k) - phi(i - 1, j + 1, k) + phi(i - 1, j - 1, k)) /
            (4 * h * h);
        const float pxz =
            (phi(i + 1, j, k + 1) - phi(i + 1, j, k - 1) - phi(i - 1, j, k + 1) + phi(i - 1, j, k - 1)) /
            (4 * h * h);
        const float pyz =
            (phi(i, j + 1, k + 1) - phi(i, j + 1, k - 1) - phi(i, j - 1, k + 1) + phi(i, j - 1, k - 1)) /
            (4 * h * h);
        const float g2 = px * px + py * py + pz * pz;
        if (g2 < 1e-6f) continue;
        const float num = pxx * (py * py + pz * pz) + pyy * (px * px + pz * pz) + pzz * (px * px + py * py) -
                          2.0f * (px * py * pxy + px * pz * pxz + py * pz * pyz);
        kappa_[cell(i, j, k)] = std::clamp(num / (g2 * std::sqrt(g2)), -limit, limit);
      }
  });
}

namespace {
constexpr int kBlock = 8;  // cells per side of a wavefront block
}  // namespace

void FlipSolver::buildWavefronts() {
  const LiquidDomain& d = domain_;
  const int bx = (d.nx + kBlock - 1) / kBlock, by = (d.ny + kBlock - 1) / kBlock,
            bz = (d.nz + kBlock - 1) / kBlock;
  const std::size_t blocks = std::size_t(bx) * std::size_t(by) * std::size_t(bz);
  const std::size_t m = cells_.size();
  auto blockOf = [&](std::size_t c) {
    const int i = int(c % std::size_t(d.nx)), j = int((c / std::size_t(d.nx)) % std::size_t(d.ny)),
              k = int(c / (std::size_t(d.nx) * std::size_t(d.ny)));
    return std::size_t(i / kBlock) +
           std::size_t(bx) * (std::size_t(j / kBlock) + std::size_t(by) * std::size_t(k / kBlock));
  };
  blockStart_.assign(blocks + 1, 0);
  for (std::size_t r = 0; r < m; ++r) ++blockStart_[blockOf(cells_[r]) + 1];
  for (std::size_t b = 0; b < blocks; ++b) blockStart_[b + 1] += blockStart_[b];
  blockRows_.resize(m);
  std::vector<std::uint32_t> next(blockStart_.begin(), blockStart_.end() - 1);
  for (std::size_t r = 0; r < m; ++r) blockRows_[next[blockOf(cells_[r])]++] = std::uint32_t(r);
  wavefronts_.assign(std::size_t(bx + by + bz), {});
  for (int k = 0; k < bz; ++k)
    for (int j = 0; j < by; ++j)
      for (int i = 0; i < bx; ++i) {
        const std::size_t b =
            std::size_t(i) + std::size_t(bx) * (std::size_t(j) + std::size_t(by) * std::size_t(k));
        if (blockStart_[b + 1] > blockStart_[b])
          wavefronts_[std::size_t(i + j + k)].push_back(std::uint32_t(b));
      }
}

template <typename F>
void FlipSolver::sweep(bool backward, F&& row) const {
  const std::size_t levels = wavefronts_.size();
  for (std::size_t l = 0; l < levels; ++l) {
    const std::vector<std::uint32_t>& front = wavefronts_[backward ? levels - 1 - l : l];
    parallel::forEach(0, front.size(), [&](std::size_t f) {
      const std::uint32_t lo = blockStart_[front[f]], hi = blockStart_[front[f] + 1];
      if (backward) {
        for (std::uint32_t o = hi; o-- > lo;) row(std::size_t(blockRows_[o]));
      } else {
        for (std::uint32_t o = lo; o < hi; ++o) row(std::size_t(blockRows_[o]));
      }
    });
  }
}

void FlipSolver::project(float dt, const FlipSettings& s, double divergence, FlipStats& stats) {
  const LiquidDomain& d = domain_;
  const int n[3] = {d.nx, d.ny, d.nz};
  const std::size_t stride[3] = {1, std::size_t(d.nx), std::size_t(d.nx) * std::size_t(d.ny)};
  auto face = [&](int a, int i, int j, int k) {
    const std::size_t fx = std::size_t(d.nx + (a == 0)), fy = std::size_t(d.ny + (a == 1));
    return std::size_t(i) + fx * (std::size_t(j) + fy * std::size_t(k));
  };
  // Liquid cells: inside the surface and not shut in by solids.
  cells_.clear();
  std::fill(row_.begin(), row_.end(), -1);
  for (int k = 0; k < d.nz; ++k)
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i) {
        if (!(phi_[cell(i, j, k)] < 0.0f)) continue;
        float open = 0.0f;
        for (int a = 0; a < 3; ++a) {
          int lo[3] = {i, j, k}, hi[3] = {i, j, k};
          hi[a] += 1;
          open += open_[a][face(a, lo[0], lo[1], lo[2])] + open_[a][face(a, hi[0], hi[1], hi[2])];
        }
        if (open <= 0.0f) continue;
        row_[cell(i, j, k)] = std::int32_t(cells_.size());
        cells_.push_back(cell(i, j, k));
      }
  // The faces the liquid flows through this step: open ones, less those between a liquid cell and an empty
  // cell whose centre lies inside a body. Such a cell is the wall's side of a cut face, not air: a free
  // surface's p = 0 there would draw the liquid into the wall.
  for (int a = 0; a < 3; ++a) {
    flux_[a] = open_[a];
    const int fx = d.nx + (a == 0), fy = d.ny + (a == 1), fz = d.nz + (a == 2);
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const std::size_t id = face(a, i, j, k);
          if (open_[a][id] <= 0.0f) continue;
          int ijk[3] = {i, j, k};
          const std::size_t hi = cell(i, j, k);
          ijk[a] -= 1;
          const std::size_t lo = cell(ijk[0], ijk[1], ijk[2]);
          const bool liquidLo = row_[lo] >= 0, liquidHi = row_[hi] >= 0;
          if ((liquidLo && !liquidHi && solidCentre_[hi] < 0.0f) ||
              (liquidHi && !liquidLo && solidCentre_[lo] < 0.0f))
            flux_[a][id] = 0.0f;
        }
    });
  }
  const std::size_t m = cells_.size();
  stats.liquidCells = m;
  diag_.assign(m, 0.0);
  rhs_.assign(m, 0.0);
  for (int a = 0; a < 3; ++a) off_[a].assign(m, 0.0f);
  // Scaled pressure P = p dt / (rho h): the face update is u -= P_hi - P_lo, and the open-fraction weighted
  // divergence of the updated field, sum_f w_f (u_f . n_f), must equal h * divergence.
  const float jumpScale = dt / (s.density * d.h);
  auto index = [&](std::size_t c, int out[3]) {
    out[0] = int(c % std::size_t(d.nx));
    out[1] = int((c / std::size_t(d.nx)) % std::size_t(d.ny));
    out[2] = int(c / (std::size_t(d.nx) * std::size_t(d.ny)));
  };
  parallel::forEach(0, m, [&](std::size_t r) {
    const std::size_t c = cells_[r];
    int ijk[3];
    index(c, ijk);
    double diag = 0.0, b = double(d.h) * divergence;
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side) {
        int f[3] = {ijk[0], ijk[1], ijk[2]};
        if (side == 1) f[a] += 1;
        const std::size_t fid = face(a, f[0], f[1], f[2]);
        const float w = flux_[a][fid];
        const float u = vel_[a][fid];
        b -= double(w) * (side == 1 ? u : -u);
        // A moving solid's share of the face carries its own velocity (Batty et al. 2007's divergence).
        if (solidVelocity_ && w < 1.0f) {
          const float us = solidVel_[a][fid];
          b -= double(1.0f - w) * (side == 1 ? us : -us);
        }
        if (w <= 0.0f) continue;
        const int nb = ijk[a] + (side == 1 ? 1 : -1);
        if (nb < 0 || nb >= n[a]) continue;
        const std::size_t cn = side == 1 ? c + stride[a] : c - stride[a];
        if (row_[cn] >= 0) {
          diag += w;
          if (side == 1) off_[a][r] = -w;
        } else {
          // Ghost fluid: the surface lies at theta h towards the air cell, where the pressure is sigma kappa.
          const float pi = phi_[c], pn = phi_[cn];
          const float theta = std::max(pi / (pi - pn), 0.01f);
          diag += w / theta;
          if (s.surfaceTension > 0.0f) {
            const float kappa = kappa_[c] + std::min(theta, 1.0f) * (kappa_[cn] - kappa_[c]);
            b += double(w) * double(s.surfaceTension * kappa * jumpScale) / theta;
          }
        }
      }
    }
    diag_[r] = diag;
    rhs_[r] = b;
  });
  std::array<std::vector<std::int32_t>, 3>& minus = minus_;
  std::array<std::vector<std::int32_t>, 3>& plus = plus_;
  for (int a = 0; a < 3; ++a) {
    minus[a].assign(m, -1);
    plus[a].assign(m, -1);
  }
  parallel::forEach(0, m, [&](std::size_t r) {
    const std::size_t c = cells_[r];
    int ijk[3];
    index(c, ijk);
    for (int a = 0; a < 3; ++a) {
      if (ijk[a] > 0) minus[a][r] = row_[c - stride[a]];
      if (ijk[a] + 1 < n[a]) plus[a][r] = row_[c + stride[a]];
    }
  });
  // MIC(0) (Bridson, "Fluid Simulation for Computer Graphics", with tau = 0.97 and the safety 0.25).
  buildWavefronts();
  precon_.assign(m, 0.0);
  sweep(false, [&](std::size_t r) {
    double e = diag_[r];
    for (int a = 0; a < 3; ++a) {
      const std::int32_t q = minus[a][r];
      if (q < 0) continue;
      const double aq = off_[a][std::size_t(q)] * precon_[std::size_t(q)];
      double others = 0.0;
      for (int b = 0; b < 3; ++b)
        if (b != a) others += off_[b][std::size_t(q)];
      e -= aq * aq +
           0.97 * off_[a][std::size_t(q)] * others * precon_[std::size_t(q)] * precon_[std::size_t(q)];
    }
    if (e < 0.25 * diag_[r]) e = diag_[r];
    precon_[r] = e > 0.0 ? 1.0 / std::sqrt(e) : 0.0;
  });
  rhs_.resize(m);
  solution_.assign(m, 0.0);
  stats.iterations = solve(rhs_, solution_, s, stats.residual);
  std::fill(pressure_.begin(), pressure_.end(), 0.0f);
  for (std::size_t r = 0; r < m; ++r) pressure_[cells_[r]] = float(solution_[r]);
  // Update the faces next to the liquid; closed faces take the walls' (zero) velocity.
  for (int a = 0; a < 3; ++a) {
    const int fx = d.nx + (a == 0), fy = d.ny + (a == 1), fz = d.nz + (a == 2);
    std::vector<char>& valid = valid_[a];
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const std::size_t id = face(a, i, j, k);
          const float w = flux_[a][id];
          if (w <= 0.0f) {
            // The box's walls hold zero normal velocity; a face inside a body takes the liquid's extrapolated
            // velocity, made tangent to the body by constrainToSolids.
            const int ia[3] = {i, j, k}, n[3] = {d.nx, d.ny, d.nz};
            const bool wall = ia[a] == 0 || ia[a] == n[a];
            vel_[a][id] = 0.0f;
            valid[id] = wall;
            continue;
          }
          int ijk[3] = {i, j, k};
          const std::size_t hiCell = cell(i, j, k);  // the cell above the face (its index is in range: w > 0)
          ijk[a] -= 1;
          const std::size_t loCell = cell(ijk[0], ijk[1], ijk[2]);
          const bool lo = row_[loCell] >= 0, hi = row_[hiCell] >= 0;
          if (!lo && !hi) {
            // Between two empty cells: in the air the transferred velocity goes on ballistically; beside a
            // body's inside it is the wall's (extrapolated and made tangent below), else gravity would
            // accelerate it into the wall step after step and the particles next to it would follow.
            if (solidCentre_[loCell] < 0.0f || solidCentre_[hiCell] < 0.0f) {
              vel_[a][id] = 0.0f;
              valid[id] = 0;
            } else {
              valid[id] = weight_[a][id] > 1e-6f;
            }
            continue;
          }
          auto ghost = [&](std::size_t in, std::size_t out) {
            // The air side's pressure from the surface condition p = sigma kappa at theta h.
            const float pi = phi_[in], pn = phi_[out];
            const float theta = std::max(pi / (pi - pn), 0.01f);
            float pg = 0.0f;
            if (s.surfaceTension > 0.0f)
              pg = s.surfaceTension * (kappa_[in] + std::min(theta, 1.0f) * (kappa_[out] - kappa_[in])) *
                   jumpScale;
            return pressure_[in] + (pg - pressure_[in]) / theta;
          };
          const float plo = lo ? pressure_[loCell] : ghost(hiCell, loCell);
          const float phi = hi ? pressure_[hiCell] : ghost(loCell, hiCell);
          vel_[a][id] -= phi - plo;
          valid[id] = 1;
        }
    });
  }
}

// Preconditioned conjugate gradients on the liquid cells' system (built by project), from x as given.
int FlipSolver::solve(const std::vector<double>& b, std::vector<double>& x, const FlipSettings& s,
                      double& residual) {
  const std::size_t m = cells_.size();
  const std::array<std::vector<std::int32_t>, 3>& minus = minus_;
  const std::array<std::vector<std::int32_t>, 3>& plus = plus_;
  auto applyPreconditioner = [&](const std::vector<double>& in, std::vector<double>& out) {
    std::vector<double>& t = q_;
    sweep(false, [&](std::size_t r) {
      double v = in[r];
      for (int a = 0; a < 3; ++a) {
        const std::int32_t q = minus[a][r];
        if (q >= 0) v -= off_[a][std::size_t(q)] * precon_[std::size_t(q)] * t[std::size_t(q)];
      }
      t[r] = v * precon_[r];
    });
    sweep(true, [&](std::size_t r) {
      double v = t[r];
      for (int a = 0; a < 3; ++a) {
        const std::int32_t q = plus[a][r];
        if (q >= 0) v -= off_[a][r] * precon_[r] * out[std::size_t(q)];
      }
      out[r] = v * precon_[r];
    });
  };
  auto apply = [&](const std::vector<double>& in, std::vector<double>& out) {
    parallel::forEach(0, m, [&](std::size_t r) {
      double v = diag_[r] * in[r];
      for (int a = 0; a < 3; ++a) {
        if (plus[a][r] >= 0) v += off_[a][r] * in[std::size_t(plus[a][r])];
        if (minus[a][r] >= 0) v += off_[a][std::size_t(minus[a][r])] * in[std::size_t(minus[a][r])];
      }
      out[r] = v;
    });
  };
  // Reductions over fixed chunks, combined in order: the same sums at any thread count.
  constexpr std::size_t kChunk = 8192;
  auto maxAbs = [](const std::vector<double>& v) {
    return parallel::reduce(
        std::size_t(0), v.size(), 0.0,
        [&](std::size_t b, std::size_t e) {
          double x = 0.0;
          for (std::size_t i = b; i < e; ++i) x = std::max(x, std::abs(v[i]));
          return x;
        },
        [](double a, double b) { return std::max(a, b); }, kChunk);
  };
  auto dot = [](const std::vector<double>& a, const std::vector<double>& b) {
    return parallel::reduce(
        std::size_t(0), a.size(), 0.0,
        [&](std::size_t lo, std::size_t hi) {
          double s = 0.0;
          for (std::size_t i = lo; i < hi; ++i) s += a[i] * b[i];
          return s;
        },
        [](double x, double y) { return x + y; }, kChunk);
  };
  r_ = b;
  const double scale = maxAbs(b);
  int iterations = 0;
  residual = 0.0;
  if (m > 0 && scale > 0.0) {
    z_.assign(m, 0.0);
    q_.assign(m, 0.0);
    s_.assign(m, 0.0);
    applyPreconditioner(r_, z_);
    s_ = z_;
    double rho = dot(z_, r_);
    std::vector<double>& as = as_;
    as.resize(m);
    for (int it = 1; it <= s.maxIterations; ++it) {
      apply(s_, as);
      const double denom = dot(s_, as);
      if (!(denom > 0.0)) break;
      const double alpha = rho / denom;
      parallel::forRange(
          0, m,
          [&](std::size_t lo, std::size_t hi) {
            for (std::size_t r = lo; r < hi; ++r) {
              x[r] += alpha * s_[r];
              r_[r] -= alpha * as[r];
            }
          },
          kChunk);
      iterations = it;
      residual = maxAbs(r_) / scale;
      if (residual <= s.tolerance) break;
      applyPreconditioner(r_, z_);
      const double rhoNew = dot(z_, r_);
      const double beta = rhoNew / rho;
      rho = rhoNew;
      parallel::forRange(
          0, m,
          [&](std::size_t lo, std::size_t hi) {
            for (std::size_t r = lo; r < hi; ++r) s_[r] = z_[r] + beta * s_[r];
          },
          kChunk);
    }
  }
  return iterations;
}

glm::vec3 FlipSolver::keepOut(glm::vec3 y, glm::vec3& u) const {
  const float h = domain_.h, margin = 0.25f * h;
  const float dist = solidDistance(y);
  if (dist < margin) {
    // The wall's velocity: a moving body's where it is the nearer solid, else the box's (zero).
    const bool onBody = solidVelocity_ && bodyDistance(y) <= dist;
    const glm::vec3 wall = onBody ? solidVelocity_(y) : glm::vec3(0.0f);
    const float e = 0.25f * h;
    glm::vec3 g{solidDistance(y + glm::vec3(e, 0, 0)) - solidDistance(y - glm::vec3(e, 0, 0)),
                solidDistance(y + glm::vec3(0, e, 0)) - solidDistance(y - glm::vec3(0, e, 0)),
                solidDistance(y + glm::vec3(0, 0, e)) - solidDistance(y - glm::vec3(0, 0, e))};
    const float len = glm::length(g);
    if (len > 1e-12f) {
      g /= len;
      y += (margin - dist) * g;
      const float un = glm::dot(u - wall, g);
      if (un < 0.0f) u -= un * g;  // free slip: no velocity into the wall, relative to the wall
    }
  }
  return glm::clamp(y, domain_.min + glm::vec3(margin), domain_.max() - glm::vec3(margin));
}

// Faces inside a body (closed, not the box's walls) get the extrapolated velocity less its component along
// the body's normal (Bridson, "Fluid Simulation for Computer Graphics", 2nd ed., sec. 5.5): particles next
// to a curved wall then slide along it instead of being carried into it and piled up against it by the
// push-out. A moving body's normal velocity replaces the component taken away.
void FlipSolver::constrainToSolids() {
  const LiquidDomain& d = domain_;
  const float e = 0.25f * d.h;
  for (int a = 0; a < 3; ++a) snapshot_[a] = vel_[a];
  for (int a = 0; a < 3; ++a) {
    const int fx = d.nx + (a == 0), fy = d.ny + (a == 1), fz = d.nz + (a == 2);
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const std::size_t id = std::size_t(i) + std::size_t(fx) * (std::size_t(j) + std::size_t(fy) * k);
          if (flux_[a][id] > 0.0f) continue;
          const int ia[3] = {i, j, k}, n[3] = {d.nx, d.ny, d.nz};
          if (ia[a] == 0 || ia[a] == n[a]) continue;
          glm::vec3 x = d.min + d.h * glm::vec3(float(i), float(j), float(k));
          for (int b = 0; b < 3; ++b)
            if (b != a) x[b] += 0.5f * d.h;
          glm::vec3 g{solidDistance(x + glm::vec3(e, 0, 0)) - solidDistance(x - glm::vec3(e, 0, 0)),
                      solidDistance(x + glm::vec3(0, e, 0)) - solidDistance(x - glm::vec3(0, e, 0)),
                      solidDistance(x + glm::vec3(0, 0, e)) - solidDistance(x - glm::vec3(0, 0, e))};
          const float len = glm::length(g);
          if (!(len > 1e-12f)) {
            vel_[a][id] = 0.0f;
            continue;
          }
          g /= len;
          const glm::vec3 u = velocity(snapshot_, x);
          const float wall = solidVelocity_ ? glm::dot(solidVelocity_(x), g) : 0.0f;
          vel_[a][id] = (u - (glm::dot(u, g) - wall) * g)[a];
        }
    });
  }
}

void FlipSolver::advect(std::span<glm::vec3> x, std::span<glm::vec3> u, float dt) const {
  parallel::forEach(
      0, x.size(),
      [&](std::size_t p) {
        const glm::vec3 mid = x[p] + 0.5f * dt * velocity(vel_, x[p]);
        x[p] = keepOut(x[p] + dt * velocity(vel_, mid), u[p]);
      },
      256);
}

// The particles' own density: where they have bunched (FLIP's grid is divergence-free, but particles
// sampling it drift together within cells and pile up against walls), more particle volume sits in a cell
// than the cell holds and the liquid's surface, splatted from them, sinks. Each step moves them apart by a
// displacement d = -grad q with div d = e, e the cell's excess of particle volume over its own volume
// (Kugelstadt, Longva, Thuerey & Bender 2019, "Implicit density projection for volume conserving
// liquids"): the same system as the pressure's, q = 0 on the free surface. Cells at the surface only push
// apart (their deficit is the surface's partial filling, not a void).
void FlipSolver::relaxDensity(std::span<glm::vec3> x, std::span<glm::vec3> u, std::span<const float> vol,
                              const FlipSettings& s, FlipStats& stats) {
  const LiquidDomain& d = domain_;
  const std::size_t m = cells_.size();
  if (m == 0 || !(s.densityRelaxation > 0.0f)) return;
  const float h = d.h;
  depositVolume(x, vol);
  const float cellVolume = h * h * h;
  double worst = 0.0;
  for (std::size_t r = 0; r < m; ++r) {
    const std::size_t c = cells_[r];
    // Next to air (not to a wall): the cell is partly filled.
    bool surface = false;
    const int ijk[3] = {int(c % std::size_t(d.nx)), int((c / std::size_t(d.nx)) % std::size_t(d.ny)),
                        int(c / (std::size_t(d.nx) * std::size_t(d.ny)))};
    const int n[3] = {d.nx, d.ny, d.nz};
    const std::size_t stride[3] = {1, std::size_t(d.nx), std::size_t(d.nx) * std::size_t(d.ny)};
    for (int a = 0; a < 3; ++a) {
      if (ijk[a] > 0 && !(phi_[c - stride[a]] < 0.0f)) surface = true;
      if (ijk[a] + 1 < n[a] && !(phi_[c + stride[a]] < 0.0f)) surface = true;
    }
    const float open = cellOpen_[c];
    double e = double(fill_[c] / (cellVolume * open)) - 1.0;
    // Next to a body the particles keep their gap from the wall, and a cut cell's deposit is shared with
    // its neighbours inside the solid: its fill reads low at rest. Pulling particles in there would move
    // water from the surface above and start waves, so such cells, like those at the surface, only push.
    if (surface || (hasBodies_ && solidCentre_[c] < 1.5f * h)) e = std::max(e, 0.0);
    worst = std::max(worst, e);
    rhs_[r] = double(h) * double(s.densityRelaxation) * e;
  }
  stats.maxCompression = float(worst);
  solution_.assign(m, 0.0);
  double residual = 0.0;
  // A positional correction needs no more than three digits.
  FlipSettings loose = s;
  loose.tolerance = std::max(s.tolerance, 1e-3);
  stats.densityIterations = solve(rhs_, solution_, loose, residual);
  std::fill(pressure_.begin(), pressure_.end(), 0.0f);
  for (std::size_t r = 0; r < m; ++r) pressure_[cells_[r]] = float(solution_[r]);
  // Face displacements (old_ is free after the transfer back), extrapolated past the liquid.
  const float limit = 0.5f * h;
  for (int a = 0; a < 3; ++a) {
    const int fx = d.nx + (a == 0), fy = d.ny + (a == 1), fz = d.nz + (a == 2);
    std::vector<float>& disp = old_[a];
    std::vector<char>& valid = valid_[a];
    parallel::forEach(0, std::size_t(fz), [&](std::size_t kk) {
      const int k = int(kk);
      for (int j = 0; j < fy; ++j)
        for (int i = 0; i < fx; ++i) {
          const std::size_t id = std::size_t(i) + std::size_t(fx) * (std::size_t(j) + std::size_t(fy) * k);
          disp[id] = 0.0f;
          valid[id] = 0;
          if (flux_[a][id] <= 0.0f) {
            valid[id] = 1;
            continue;
          }
          int ijk[3] = {i, j, k};
          const std::size_t hiCell = cell(i, j, k);
          ijk[a] -= 1;
          const std::size_t loCell = cell(ijk[0], ijk[1], ijk[2]);
          const bool lo = row_[loCell] >= 0, hi = row_[hiCell] >= 0;
          if (!lo && !hi) continue;
          auto ghost = [&](std::size_t in, std::size_t out) {
            const float theta = std::max(phi_[in] / (phi_[in] - phi_[out]), 0.01f);
            return pressure_[in] - pressure_[in] / theta;
          };
          const float qlo = lo ? pressure_[loCell] : ghost(hiCell, loCell);
          const float qhi = hi ? pressure_[hiCell] : ghost(loCell, hiCell);
          disp[id] = std::clamp(-(qhi - qlo), -limit, limit);
          valid[id] = 1;
        }
    });
    extrapolate(a, disp, valid, 2);
  }
  parallel::forEach(
      0, x.size(), [&](std::size_t p) { x[p] = keepOut(x[p] + velocity(old_, x[p]), u[p]); }, 256);
}

FlipStats FlipSolver::step(std::span<glm::vec3> x, std::span<glm::vec3> u, std::span<glm::mat3> affine,
                           std::span<const float> vol, std::span<glm::vec3> omega,
                           const UniformGrid<float>& surface, double targetVolume, double volume, float dt,
                           const FlipSettings& s, Profiler& profiler) {
  FlipStats stats;
  const bool apic = s.affine && affine.size() == x.size();
  {
    auto scope = profiler.scope("transfer");
    particlesToGrid(x, u, apic ? std::span<const glm::mat3>(affine) : std::span<const glm::mat3>());
  }
  {
    {
      auto pressureScope = profiler.scope("pressure");
      for (int a = 0; a < 3; ++a) {
        const float g = s.gravity[a] * dt;
        vel_[a] = old_[a];
        for (float& v : vel_[a]) v += g;
      }
      classify(surface, x, vol);
    }
    if (s.viscosity > 0.0f) {  // its own profiler row, not inside the pressure's
      auto viscosityScope = profiler.scope("viscosity");
      viscositySolver_.setNoSlip(s.noSlip);
      const ViscositySolver::Result r =
          viscositySolver_.solve(domain_, phi_, cellOpen_, open_, vel_, s.viscosity * dt, 1e-4, 500);
      stats.viscosityIterations = r.iterations;
    }
    auto pressureScope = profiler.scope("pressure");
    curvature(s);
    stats.maxCurvature = 0.0f;
    for (std::size_t c = 0; c < phi_.size(); ++c)
      if (std::abs(phi_[c]) < domain_.h)
        stats.maxCurvature = std::max(stats.maxCurvature, std::abs(kappa_[c]));
    const double divergence = s.volumeRate > 0.0f && targetVolume > 0.0
                                  ? double(s.volumeRate) * (targetVolume - volume) / targetVolume
                                  : 0.0;
    project(dt, s, divergence, stats);
    computeLoads(dt, s);
    for (int a = 0; a < 3; ++a) extrapolate(a, vel_[a], valid_[a], kExtrapolationLayers);
    constrainToSolids();
    // FLIP's change on a closed face is not the liquid's: the face holds the wall's constraint, not a
    // transferred value. Taking it as zero there keeps wall-adjacent particles from a kick of -u_old each
    // step.
    for (int a = 0; a < 3; ++a) {
      parallel::forRange(0, vel_[a].size(), [&](std::size_t b, std::size_t e) {
        for (std::size_t id = b; id < e; ++id)
          if (flux_[a][id] <= 0.0f) old_[a][id] = vel_[a][id];
      });
    }
  }
  {
    auto transferScope = profiler.scope("transfer");
    // Grid -> particles: FLIP's change of the grid velocity, blended with PIC's interpolated velocity; or
    // APIC's interpolated velocity and its gradient.
    const float alpha = s.flipRatio;
    computeCurl();
    parallel::forEach(
        0, x.size(),
        [&](std::size_t p) {
          omega[p] = sampleCells(curl_, x[p]);
          if (apic) {
            const glm::vec3 unew = velocity(vel_, x[p]);
            u[p] = unew;
            for (int a = 0; a < 3; ++a) {
              const glm::vec3 g = sampleGradient(a, vel_[a], x[p]);
              for (int b = 0; b < 3; ++b) affine[p][b][a] = g[b];
            }
            return;
          }
          glm::vec3 unew(0.0f), uold(0.0f);
          for (int c = 0; c < 3; ++c) {
            const glm::vec2 both = samplePair(c, vel_[c], old_[c], x[p]);
            unew[c] = both.x;
            uold[c] = both.y;
          }
          // Next to a body FLIP's change feeds the transfer's error at the cut cells back into the particles
          // step after step; the blend goes over to PIC within 1.5 h of a body's surface.
          float a = alpha;
          if (hasBodies_) a *= std::clamp(bodyDistance(x[p]) / (1.5f * domain_.h), 0.0f, 1.0f);
          u[p] = a * (u[p] + unew - uold) + (1.0f - a) * unew;
        },
        256);
  }
  {
    auto scope = profiler.scope("advect");
    advect(x, u, dt);
  }
  {
    auto scope = profiler.scope("relax");
    relaxDensity(x, u, vol, s, stats);
  }
  double energy = 0.0;
  float maxSpeed = 0.0f;
  for (std::size_t p = 0; p < x.size(); ++p) {
    const float s2 = glm::dot(u[p], u[p]);
    maxSpeed = std::max(maxSpeed, s2);
    energy += 0.5 * double(s.density) * double(vol[p]) * double(s2);
  }
  stats.maxSpeed = std::sqrt(maxSpeed);
  stats.kineticEnergy = energy;
  return stats;
}

void FlipSolver::keepOutOfSolids(std::span<glm::vec3> x, std::span<glm::vec3> u) const {
  parallel::forEach(
      0, x.size(), [&](std::size_t p) { x[p] = keepOut(x[p], u[p]); }, 1024);
}

void FlipSolver::setLoadOwner(std::function<int(const glm::vec3&)> owner, int count) {
  loadOwner_ = count > 0 ? std::move(owner) : std::function<int(const glm::vec3&)>{};
  loads_.assign(std::size_t(std::max(count, 0)), SolidLoad{});
}

void FlipSolver::computeLoads(float dt, const FlipSettings& s) {
  for (SolidLoad& l : loads_) l = SolidLoad{};
  if (!loadOwner_ || !hasBodies_) return;
  const LiquidDomain& d = domain_;
  const double toPressure = double(s.density) * d.h / dt, area = double(d.h) * d.h;
  const int n[3] = {d.nx, d.ny, d.nz};
  for (std::size_t c : cells_) {
    if (!(solidCentre_[c] < 2.0f * d.h)) continue;
    const int ijk[3] = {int(c % std::size_t(d.nx)), int((c / std::size_t(d.nx)) % std::size_t(d.ny)),
                        int(c / (std::size_t(d.nx) * std::size_t(d.ny)))};
    glm::dvec3 surface(0.0);  // the solid's area vector in the cell, out of the liquid
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        int f[3] = {ijk[0], ijk[1], ijk[2]};
        f[a] += side;
        const std::size_t fx = std::size_t(d.nx + (a == 0)), fy = std::size_t(d.ny + (a == 1));
        const std::size_t id = std::size_t(f[0]) + fx * (std::size_t(f[1]) + fy * std::size_t(f[2]));
        // The box's own walls are not a body's: count them as open.
        const double w = (f[a] == 0 || f[a] == n[a]) ? 1.0 : double(flux_[a][id]);
        surface[a] -= w * area * (side == 1 ? 1.0 : -1.0);
      }
    if (glm::dot(surface, surface) == 0.0) continue;
    const glm::vec3 x = d.cellCentre(ijk[0], ijk[1], ijk[2]);
    const int owner = loadOwner_(x);
    if (owner < 0 || std::size_t(owner) >= loads_.size()) continue;
    const glm::dvec3 force = double(pressure_[c]) * toPressure * surface;
    loads_[std::size_t(owner)].force += force;
    loads_[std::size_t(owner)].moment += glm::cross(glm::dvec3(x), force);
  }
}

double FlipSolver::stableStep(std::span<const glm::vec3> u, double cfl, const FlipSettings& s) const {
  float maxSpeed = 0.0f;
  for (const glm::vec3& v : u) maxSpeed = std::max(maxSpeed, glm::dot(v, v));
  const double h = domain_.h;
  double dt = cfl * h / (std::sqrt(double(maxSpeed)) + std::sqrt(h * double(glm::length(s.gravity))) + 1e-12);
  if (s.surfaceTension > 0.0f)
    dt = std::min(
        dt, std::sqrt(0.5 * double(s.density) * h * h * h / (2.0 * std::numbers::pi * s.surfaceTension)));
  return dt;
}

}  // namespace eddy
