#include "sim/dynamics/remesh.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <string>
#include <tuple>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "engine/error.h"
#include "engine/lambda42.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

// Per sorted slot: lattice coordinate and the fields (content = field * volume is formed in double, exactly).
struct Source {
  glm::dvec3 u;
  glm::vec3 omega;
  float volume, rho, age, flame;
  double temp, fuel, smoke;
};

struct Maxima {
  float omega = 0.0f, rho = 0.0f;
  double temp = 0.0, fuel = 0.0, smoke = 0.0;
};

struct Dropped {
  glm::dvec3 strength{0.0};
  double density = 0.0;
};

template <typename T>
inline T at(const std::vector<T>& v, std::size_t i) {
  return i < v.size() ? v[i] : T(0);
}

bool lexLess(const glm::ivec3& a, const glm::ivec3& b) {
  return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x);
}

// dst = src dilated by a window of w along `axis`: dst[n] = OR src[n-w+1..n]; dst is w-1 longer on that
// axis.
void dilate(const std::vector<unsigned char>& src, glm::ivec3 dims, int axis, int w,
            std::vector<unsigned char>& dst) {
  glm::ivec3 out = dims;
  out[axis] += w - 1;
  dst.assign(std::size_t(out.x) * out.y * out.z, 0);
  parallel::forEach(
      0, std::size_t(out.z),
      [&](std::size_t zz) {
        const int z = int(zz);
        for (int y = 0; y < out.y; ++y)
          for (int x = 0; x < out.x; ++x) {
            const glm::ivec3 p(x, y, z);
            unsigned char m = 0;
            for (int d = 0; d < w && !m; ++d) {
              glm::ivec3 q = p;
              q[axis] -= d;
              if (q[axis] < 0 || q[axis] >= dims[axis]) continue;
              m = src[std::size_t(q.x) +
                      std::size_t(dims.x) * (std::size_t(q.y) + std::size_t(dims.y) * q.z)];
            }
            dst[std::size_t(x) + std::size_t(out.x) * (std::size_t(y) + std::size_t(out.y) * zz)] = m;
          }
      },
      1);
}

}  // namespace

RemeshStats Remesher::remesh(const Vortons& in, const RemeshSettings& settings, Vortons& out) {
  const float h = settings.spacing;
  if (!(h > 0.0f) || !std::isfinite(h))
    throw InputError("remesh: spacing must be positive and finite, got " + std::to_string(h));
  if (!(settings.dropThreshold >= 0.0f)) throw InputError("remesh: dropThreshold must be >= 0");
  RemeshStats stats;
  const std::size_t n = in.size();
  stats.input = n;
  out.clear();
  if (n == 0) return stats;

  // Half-width of the kernel's support, in spacings: a particle in cell c reaches nodes c-half+1 .. c+half.
  const int half = settings.kernel == RemeshKernel::Lambda42 ? 3 : 2;
  const int window = 2 * half;
  cells_.build(in.position, h, settings.origin);
  const auto order = cells_.order();

  std::vector<Source> src(n);
  parallel::forEach(
      0, n,
      [&](std::size_t s) {
        const std::size_t i = order[s];
        src[s] = {cells_.lattice(in.position[i]), in.vorticity[i], in.volume[i],
                  at(in.densityExcess, i),        at(in.age, i),   at(in.flame, i),
                  at(in.temperature, i),          at(in.fuel, i),  at(in.smoke, i)};
      },
      4096);
  const Maxima mx = parallel::reduce(
      0, n, Maxima{},
      [&](std::size_t b, std::size_t e) {
        Maxima m;
        for (std::size_t s = b; s < e; ++s) {
          m.omega = std::max(m.omega, glm::length(src[s].omega));
          m.rho = std::max(m.rho, std::abs(src[s].rho));
          m.temp = std::max(m.temp, std::abs(src[s].temp));
          m.fuel = std::max(m.fuel, std::abs(src[s].fuel));
          m.smoke = std::max(m.smoke, std::abs(src[s].smoke));
        }
        return m;
      },
      [](const Maxima& a, const Maxima& b) {
        return Maxima{std::max(a.omega, b.omega), std::max(a.rho, b.rho), std::max(a.temp, b.temp),
                      std::max(a.fuel, b.fuel), std::max(a.smoke, b.smoke)};
      });

  // The nodes within reach of some particle, in ascending (z, y, x) order in both layouts.
  nodes_.clear();
  if (!cells_.hashed()) {
    const glm::ivec3 lo = cells_.boxLo(), d = cells_.boxDims();
    mask_.assign(std::size_t(d.x) * d.y * d.z, 0);
    parallel::forEach(
        0, n,
        [&](std::size_t s) {
          const glm::ivec3 c = CellList::cellOfLattice(src[s].u) - lo;
          const std::size_t k =
              std::size_t(c.x) + std::size_t(d.x) * (std::size_t(c.y) + std::size_t(d.y) * c.z);
          std::atomic_ref<unsigned char>(mask_[k]).store(1, std::memory_order_relaxed);
        },
        4096);
    std::vector<unsigned char> a;
    const int grow = window - 1;
    dilate(mask_, d, 0, window, tmp_);
    dilate(tmp_, d + glm::ivec3(grow, 0, 0), 1, window, a);
    dilate(a, d + glm::ivec3(grow, grow, 0), 2, window, tmp_);
    const glm::ivec3 nd = d + grow, nlo = lo - (half - 1);
    const std::size_t plane = std::size_t(nd.x) * nd.y;
    std::vector<std::size_t> start(std::size_t(nd.z) + 1, 0);
    parallel::forEach(0, std::size_t(nd.z), [&](std::size_t z) {
      start[z + 1] = std::size_t(std::count(tmp_.begin() + z * plane, tmp_.begin() + (z + 1) * plane, 1));
    });
    for (int z = 0; z < nd.z; ++z) start[z + 1] += start[z];
    nodes_.resize(start.back());
    parallel::forEach(0, std::size_t(nd.z), [&](std::size_t z) {
      std::size_t o = start[z];
      for (int y = 0; y < nd.y; ++y)
        for (int x = 0; x < nd.x; ++x)
          if (tmp_[z * plane + std::size_t(y) * nd.x + x]) nodes_[o++] = nlo + glm::ivec3(x, y, int(z));
    });
  } else {
    const std::size_t reach = std::size_t(window) * window * window;
    nodes_.resize(reach * n);
    parallel::forEach(
        0, n,
        [&](std::size_t p) {
          const glm::ivec3 c = CellList::cellOfLattice(src[p].u);
          std::size_t o = reach * p;
          for (int z = 1 - half; z <= half; ++z)
            for (int y = 1 - half; y <= half; ++y)
              for (int x = 1 - half; x <= half; ++x) nodes_[o++] = c + glm::ivec3(x, y, z);
        },
        1024);
    std::sort(nodes_.begin(), nodes_.end(), lexLess);
    nodes_.erase(std::unique(nodes_.begin(), nodes_.end()), nodes_.end());
  }
  const std::size_t m = nodes_.size();
  stats.nodes = m;

  // Gather: each node sums the (2 half)^3 cells around it in a fixed order, in double.
  const double invCell = 1.0 / (double(h) * h * h);
  omega_.resize(m);
  rho_.resize(m);
  temp_.resize(m);
  fuel_.resize(m);
  smoke_.resize(m);
  flame_.resize(m);
  age_.resize(m);
  const auto gather = [&](auto kernel) {
    // Each particle's kernel weights per axis at the 2 half nodes it reaches, once: the gather below meets
    // every (node, particle) pair, (2 half)^3 of them per particle, and looks its weight up from these.
    axisWeights_.resize(n);
    cellX_.resize(n);
    parallel::forEach(
        0, n,
        [&](std::size_t p) {
          const glm::dvec3 u = src[p].u;
          const glm::ivec3 c = CellList::cellOfLattice(u);
          cellX_[p] = c.x;
          for (int axis = 0; axis < 3; ++axis) {
            const double f = u[axis] - c[axis];
            for (int j = 0; j < window; ++j) axisWeights_[p][6 * axis + j] = kernel(f - (j - half + 1));
          }
        },
        4096);
    parallel::forEach(
        0, m,
        [&](std::size_t q) {
          const glm::ivec3 k = nodes_[q];
          glm::dvec3 w(0.0);
          double r = 0.0, t = 0.0, f = 0.0, sm = 0.0, fl = 0.0, a = 0.0, aw = 0.0;
          // The thermal scalars' range over the contributing particles: M4' overshoots at a front (its
          // negative lobes), and repeated remeshing would grow new extrema of temperature, fuel and soot.
          double tLo = HUGE_VAL, tHi = -HUGE_VAL, fLo = HUGE_VAL, fHi = -HUGE_VAL, sLo = HUGE_VAL,
                 sHi = -HUGE_VAL;
          // Node k takes weight j = k - c + half - 1 of a particle in cell c.
          for (int z = k.z - half; z < k.z + half; ++z)
            for (int y = k.y - half; y < k.y + half; ++y) {
              const int jy = 6 + k.y - y + half - 1, jz = 12 + k.z - z + half - 1;
              cells_.forEachInRow(k.x - half, k.x + half - 1, y, z, [&](std::uint32_t s) {
                const Source& p = src[s];
                const std::array<double, 18>& aw3 = axisWeights_[s];
                const int jx = k.x - cellX_[s] + half - 1;
                const double wt = aw3[jx] * aw3[jy] * aw3[jz] * p.volume;
                w += wt * glm::dvec3(p.omega);
                r += wt * p.rho;
                t += wt * p.temp;
                f += wt * p.fuel;
                sm += wt * p.smoke;
                if (wt != 0.0) {
                  tLo = std::min(tLo, p.temp), tHi = std::max(tHi, p.temp);
                  fLo = std::min(fLo, p.fuel), fHi = std::max(fHi, p.fuel);
                  sLo = std::min(sLo, p.smoke), sHi = std::max(sHi, p.smoke);
                }
                fl += wt * p.flame;
                a += std::abs(wt) * p.age;
                aw += std::abs(wt);
              });
            }
          omega_[q] = glm::vec3(w * invCell);
          rho_[q] = float(r * invCell);
          // Clipped to that range (the remesh stage restores the clipped content, sim/dynamics/remesh.h).
          const bool any = tLo <= tHi && settings.clipScalars;
          temp_[q] = any ? std::clamp(t * invCell, std::min(tLo, 0.0), tHi) : t * invCell;
          fuel_[q] = any ? std::clamp(f * invCell, std::min(fLo, 0.0), fHi) : f * invCell;
          smoke_[q] = any ? std::clamp(sm * invCell, std::min(sLo, 0.0), sHi) : sm * invCell;
          flame_[q] = float(fl * invCell);
          age_[q] = aw > 0.0 ? float(a / aw) : 0.0f;
        },
        256);
  };
  if (settings.kernel == RemeshKernel::Lambda42)
    gather([](double u) { return lambda42(u); });
  else
    gather([](double u) { return m4prime(u); });

  const float thr = settings.dropThreshold;
  keep_.resize(m);
  parallel::forEach(
      0, m,
      [&](std::size_t q) {
        keep_[q] = glm::length(omega_[q]) > thr * mx.omega || std::abs(rho_[q]) > thr * mx.rho ||
                   std::abs(temp_[q]) > thr * mx.temp || std::abs(fuel_[q]) > thr * mx.fuel ||
                   std::abs(smoke_[q]) > thr * mx.smoke;
      },
      4096);
  const double cellVolume = double(h) * h * h;
  const Dropped dropped = parallel::reduce(
      0, m, Dropped{},
      [&](std::size_t b, std::size_t e) {
        Dropped d;
        for (std::size_t q = b; q < e; ++q)
          if (!keep_[q]) {
            d.strength += glm::dvec3(omega_[q]) * cellVolume;
            d.density += double(rho_[q]) * cellVolume;
          }
        return d;
      },
      [](const Dropped& a, const Dropped& b) {
        return Dropped{a.strength + b.strength, a.density + b.density};
      });
  stats.droppedStrength = dropped.strength;
  stats.droppedDensity = dropped.density;

  const std::size_t kept = std::size_t(std::count(keep_.begin(), keep_.end(), 1));
  out.reserve(kept);
  const glm::dvec3 o(settings.origin);
  const float volume = float(cellVolume);
  for (std::size_t q = 0; q < m; ++q) {
    if (!keep_[q]) continue;
    out.add(glm::vec3(o + glm::dvec3(nodes_[q]) * double(h)), omega_[q], h, volume, rho_[q]);
    out.temperature.back() = temp_[q];
    out.fuel.back() = fuel_[q];
    out.smoke.back() = smoke_[q];
    out.flame.back() = flame_[q];
    out.age.back() = age_[q];
  }
  stats.kept = kept;
  return stats;
}

StrengthMoments strengthMoments(const Vortons& v) {
  return parallel::reduce(
      0, v.size(), StrengthMoments{},
      [&](std::size_t b, std::size_t e) {
        StrengthMoments m;
        for (std::size_t i = b; i < e; ++i) {
          const glm::dvec3 a = glm::dvec3(v.vorticity[i]) * double(v.volume[i]);
          m.strength += a;
          m.impulse += 0.5 * glm::cross(glm::dvec3(v.position[i]), a);
          m.mass += double(v.densityExcess[i]) * v.volume[i];
          m.heat += v.temperature[i] * v.volume[i];
          m.fuel += v.fuel[i] * v.volume[i];
          m.smoke += v.smoke[i] * v.volume[i];
        }
        return m;
      },
      [](const StrengthMoments& a, const StrengthMoments& b) {
        return StrengthMoments{a.strength + b.strength, a.impulse + b.impulse, a.mass + b.mass,
                               a.heat + b.heat,         a.fuel + b.fuel,       a.smoke + b.smoke};
      });
}

void restoreMoments(Vortons& v, const StrengthMoments& target) {
  const std::size_t n = v.size();
  const StrengthMoments now = strengthMoments(v);
  double absMass = 0.0;
  for (std::size_t i = 0; i < n; ++i) absMass += std::abs(double(v.densityExcess[i])) * v.volume[i];
  if (absMass > 0.0) {
    const double f = (target.mass - now.mass) / absMass;
    for (std::size_t i = 0; i < n; ++i) v.densityExcess[i] += float(f * std::abs(v.densityExcess[i]));
  }
  // The thermal contents likewise, in double.
  for (auto [field, want, have] :
       {std::tuple{&v.temperature, target.heat, now.heat}, std::tuple{&v.fuel, target.fuel, now.fuel},
        std::tuple{&v.smoke, target.smoke, now.smoke}}) {
    double absolute = 0.0;
    for (std::size_t i = 0; i < n; ++i) absolute += std::abs((*field)[i]) * v.volume[i];
    if (!(absolute > 0.0)) continue;
    const double f = (want - have) / absolute;
    for (std::size_t i = 0; i < n; ++i) (*field)[i] += f * std::abs((*field)[i]);
  }
  double total = 0.0;
  glm::dvec3 c(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = double(glm::length(v.vorticity[i])) * v.volume[i];
    total += w;
    c += w * glm::dvec3(v.position[i]);
  }
  if (!(total > 0.0)) return;
  c /= total;
  glm::dmat3 J(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = double(glm::length(v.vorticity[i])) * v.volume[i] / total;
    const glm::dvec3 r = glm::dvec3(v.position[i]) - c;
    J += w * (glm::dot(r, r) * glm::dmat3(1.0) - glm::outerProduct(r, r));
  }
  const glm::dvec3 a = target.strength - now.strength;
  const glm::dvec3 rhs = 2.0 * (target.impulse - now.impulse) - glm::cross(c, a);
  // J is singular only for particles on one line (then no b can change the impulse about that line).
  const double det = glm::determinant(J);
  const glm::dvec3 b = std::abs(det) > 1e-30 * std::pow(glm::dot(J[0], J[0]) + 1e-300, 1.5)
                           ? glm::inverse(J) * rhs
                           : glm::dvec3(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = double(glm::length(v.vorticity[i])) * v.volume[i] / total;
    const glm::dvec3 r = glm::dvec3(v.position[i]) - c;
    v.vorticity[i] += glm::vec3(w * (a + glm::cross(b, r)) / double(v.volume[i]));
  }
}

}  // namespace eddy
