#include "sim/velocity/treecode_solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include <tbb/parallel_sort.h>

#include "engine/parallel.h"
#include "sim/velocity/direct_sum.h"

namespace eddy {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr int kMortonBits = 21;            // per axis: 63-bit keys
constexpr std::size_t kBlock = 64;         // targets sharing one interaction list
constexpr std::uint32_t kDirectBelow = 5;  // cells with fewer vortons are summed directly (cheaper, exact)
constexpr float kGaussianFarCores = 5.0f;  // Gaussian far field only beyond 5 delta (kernel = 1/r^3 to 2e-5)
// (1e-4 m)^2: nearer than this, G^9 in the far-field gradient can overflow float.
constexpr float kMinFarDistance2 = 1e-8f;

// Far-field table fields (one float each per cell).
enum Field : int {
  kCx = 0,
  kCy,
  kCz,  // expansion centre
  kE2,  // regularization delta^2 of the expanded Green's function (0: singular)
  kMx,
  kMy,
  kMz,       // monopole sum s, s = alpha / (4 pi)
  kD = 7,    // dipole D_ka = sum s_k x_a, k-major (9)
  kAD = 16,  // (D_zy - D_yz, D_xz - D_zx, D_yx - D_xy)
  kQ = 19,   // quadrupole Q_kab = sum s_k x_a x_b, k-major, ab in xx xy xz yy yz zz (18)
  kT = 37,   // trace_k = Q_kxx + Q_kyy + Q_kzz (3)
};
static_assert(kT + 3 == TreecodeSolver::kCellFields);

std::uint64_t spread3(std::uint32_t a) {
  std::uint64_t x = a & 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

struct Box {
  glm::vec3 lo{std::numeric_limits<float>::max()}, hi{-std::numeric_limits<float>::max()};
  void add(const glm::vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void add(const Box& b) {
    lo = glm::min(lo, b.lo);
    hi = glm::max(hi, b.hi);
  }
};

Box bounds(std::span<const glm::vec3> p) {
  return parallel::reduce(
      0, p.size(), Box{},
      [&](std::size_t b, std::size_t e) {
        Box box;
        for (std::size_t i = b; i < e; ++i) box.add(p[i]);
        return box;
      },
      [](Box a, const Box& b) {
        a.add(b);
        return a;
      });
}

// Morton order of points: perm[rank] = index, codes[rank] ascending (ties broken by index: deterministic).
void mortonOrder(std::span<const glm::vec3> p, std::vector<std::uint64_t>& codes,
                 std::vector<std::uint32_t>& perm) {
  const std::size_t n = p.size();
  const Box box = bounds(p);
  const glm::vec3 extent = box.hi - box.lo;
  const float size = std::max({extent.x, extent.y, extent.z, 1e-30f});
  const float scale = float((1u << kMortonBits) - 1) / size;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  parallel::forEach(
      0, n,
      [&](std::size_t i) {
        const glm::vec3 q = (p[i] - box.lo) * scale;
        const auto cell = [](float v) {
          return std::uint32_t(std::clamp(v, 0.0f, float((1u << kMortonBits) - 1)));
        };
        keyed[i] = {spread3(cell(q.x)) << 2 | spread3(cell(q.y)) << 1 | spread3(cell(q.z)), std::uint32_t(i)};
      },
      1024);
  tbb::parallel_sort(keyed.begin(), keyed.end());
  codes.resize(n);
  perm.resize(n);
  parallel::forEach(
      0, n,
      [&](std::size_t i) {
        codes[i] = keyed[i].first;
        perm[i] = keyed[i].second;
      },
      4096);
}

// Moments in double while building (shifts of large sums lose float precision).
struct Moments {
  double w = 0, wx[3] = {}, x[3] = {}, wd2 = 0, d2max = 0, count = 0;  // sums for centre and regularization
  double c[3] = {}, M[3] = {}, D[9] = {}, Q[18] = {}, radius = 0;
};

constexpr int qIndex(int a, int b) {
  const int lo = a < b ? a : b, hi = a < b ? b : a;
  return lo == 0 ? hi : lo == 1 ? 2 + hi : 5;
}

void setCentre(Moments& m) {
  for (int a = 0; a < 3; ++a) m.c[a] = m.w > 0 ? m.wx[a] / m.w : m.x[a] / m.count;
}

// Moments of a leaf straight from its vortons.
void leafMoments(const kernels::SourceBuffers& s, CoreKind core, std::size_t b, std::size_t e, Moments& m) {
  for (std::size_t j = b; j < e; ++j) {
    const double x[3] = {s.x[j], s.y[j], s.z[j]};
    const double w =
        std::sqrt(double(s.sx[j]) * s.sx[j] + double(s.sy[j]) * s.sy[j] + double(s.sz[j]) * s.sz[j]);
    const double d2 = core == CoreKind::RosenheadMoore ? s.c[j] : 1.0 / (double(s.c[j]) * s.c[j]);
    m.w += w;
    for (int a = 0; a < 3; ++a) {
      m.wx[a] += w * x[a];
      m.x[a] += x[a];
    }
    m.wd2 += w * d2;
    m.d2max = std::max(m.d2max, d2);
    m.count += 1;
  }
  setCentre(m);
  for (std::size_t j = b; j < e; ++j) {
    const double r[3] = {s.x[j] - m.c[0], s.y[j] - m.c[1], s.z[j] - m.c[2]};
    const double sv[3] = {s.sx[j], s.sy[j], s.sz[j]};
    m.radius = std::max(m.radius, std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]));
    for (int k = 0; k < 3; ++k) {
      m.M[k] += sv[k];
      for (int a = 0; a < 3; ++a) {
        m.D[3 * k + a] += sv[k] * r[a];
        for (int b2 = a; b2 < 3; ++b2) m.Q[6 * k + qIndex(a, b2)] += sv[k] * r[a] * r[b2];
      }
    }
  }
}

// Moments of an internal cell from its children's, shifted to the new centre (h = child centre - centre).
void mergeMoments(const Moments* children, int count, Moments& m) {
  for (int i = 0; i < count; ++i) {
    const Moments& ch = children[i];
    m.w += ch.w;
    for (int a = 0; a < 3; ++a) {
      m.wx[a] += ch.wx[a];
      m.x[a] += ch.x[a];
    }
    m.wd2 += ch.wd2;
    m.d2max = std::max(m.d2max, ch.d2max);
    m.count += ch.count;
  }
  setCentre(m);
  for (int i = 0; i < count; ++i) {
    const Moments& ch = children[i];
    const double h[3] = {ch.c[0] - m.c[0], ch.c[1] - m.c[1], ch.c[2] - m.c[2]};
    m.radius = std::max(m.radius, std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) + ch.radius);
    for (int k = 0; k < 3; ++k) {
      m.M[k] += ch.M[k];
      for (int a = 0; a < 3; ++a) {
        m.D[3 * k + a] += ch.D[3 * k + a] + ch.M[k] * h[a];
        for (int b = a; b < 3; ++b) {
          m.Q[6 * k + qIndex(a, b)] += ch.Q[6 * k + qIndex(a, b)] + ch.D[3 * k + a] * h[b] +
                                       ch.D[3 * k + b] * h[a] + ch.M[k] * h[a] * h[b];
        }
      }
    }
  }
}

void writeCell(const Moments& m, CoreKind core, float* f) {
  for (int a = 0; a < 3; ++a) f[kCx + a] = float(m.c[a]);
  f[kE2] = core == CoreKind::RosenheadMoore ? float(m.w > 0 ? m.wd2 / m.w : m.d2max) : 0.0f;
  for (int k = 0; k < 3; ++k) f[kMx + k] = float(m.M[k]);
  for (int i = 0; i < 9; ++i) f[kD + i] = float(m.D[i]);
  f[kAD + 0] = float(m.D[3 * 2 + 1] - m.D[3 * 1 + 2]);
  f[kAD + 1] = float(m.D[3 * 0 + 2] - m.D[3 * 2 + 0]);
  f[kAD + 2] = float(m.D[3 * 1 + 0] - m.D[3 * 0 + 1]);
  for (int i = 0; i < 18; ++i) f[kQ + i] = float(m.Q[i]);
  for (int k = 0; k < 3; ++k) f[kT + k] = float(m.Q[6 * k + 0] + m.Q[6 * k + 3] + m.Q[6 * k + 5]);
}

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define EDDY_KERNEL_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define EDDY_KERNEL_CLONES
#endif

// Far field of `n` cells stored field-major (field f of cell i at t[f * n + i]) at `at`. The vector potential
// psi = sum_cells [M G - D . grad G + Q : grad grad G / 2], G = (|d|^2 + e2)^(-1/2), d = at - c, and u = curl
// psi:
//   u = q3 (M x d + aD) + d x (w - 3 q5 v) + 3 q5 b,  v = D d,  P_k = Q_k d,  w_k = -7.5 q7 d.P_k + 1.5 q5 tr
//   Q_k, b = (P_zy - P_yz, P_xz - P_zx, P_yx - P_xy),  q_n = G^n.
EDDY_KERNEL_CLONES glm::vec3 farVelocity(const float* __restrict t, std::size_t n, const glm::vec3& at) {
  const float ax = at.x, ay = at.y, az = at.z;
  float ux = 0, uy = 0, uz = 0;
#pragma omp simd reduction(+ : ux, uy, uz)
  for (std::size_t i = 0; i < n; ++i) {
#define F(k) t[(k)*n + i]
    const float dx = ax - F(kCx), dy = ay - F(kCy), dz = az - F(kCz);
    const float q1 = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz + F(kE2));
    const float q2 = q1 * q1, q3 = q1 * q2, q5 = q3 * q2, q7 = q5 * q2;
    const float mx = F(kMx), my = F(kMy), mz = F(kMz);
    const float vx = F(kD + 0) * dx + F(kD + 1) * dy + F(kD + 2) * dz;
    const float vy = F(kD + 3) * dx + F(kD + 4) * dy + F(kD + 5) * dz;
    const float vz = F(kD + 6) * dx + F(kD + 7) * dy + F(kD + 8) * dz;
    // P_k = Q_k d for k = x, y, z.
    const float pxx = F(kQ + 0) * dx + F(kQ + 1) * dy + F(kQ + 2) * dz;
    const float pxy = F(kQ + 1) * dx + F(kQ + 3) * dy + F(kQ + 4) * dz;
    const float pxz = F(kQ + 2) * dx + F(kQ + 4) * dy + F(kQ + 5) * dz;
    const float pyx = F(kQ + 6) * dx + F(kQ + 7) * dy + F(kQ + 8) * dz;
    const float pyy = F(kQ + 7) * dx + F(kQ + 9) * dy + F(kQ + 10) * dz;
    const float pyz = F(kQ + 8) * dx + F(kQ + 10) * dy + F(kQ + 11) * dz;
    const float pzx = F(kQ + 12) * dx + F(kQ + 13) * dy + F(kQ + 14) * dz;
    const float pzy = F(kQ + 13) * dx + F(kQ + 15) * dy + F(kQ + 16) * dz;
    const float pzz = F(kQ + 14) * dx + F(kQ + 16) * dy + F(kQ + 17) * dz;
    const float c7 = -7.5f * q7, c5 = 1.5f * q5, c3 = 3.0f * q5;
    const float wx = c7 * (dx * pxx + dy * pxy + dz * pxz) + c5 * F(kT + 0) - c3 * vx;
    const float wy = c7 * (dx * pyx + dy * pyy + dz * pyz) + c5 * F(kT + 1) - c3 * vy;
    const float wz = c7 * (dx * pzx + dy * pzy + dz * pzz) + c5 * F(kT + 2) - c3 * vz;
    ux += q3 * (my * dz - mz * dy + F(kAD + 0)) + (dy * wz - dz * wy) + c3 * (pzy - pyz);
    uy += q3 * (mz * dx - mx * dz + F(kAD + 1)) + (dz * wx - dx * wz) + c3 * (pxz - pzx);
    uz += q3 * (mx * dy - my * dx + F(kAD + 2)) + (dx * wy - dy * wx) + c3 * (pyx - pxy);
  }
  return {ux, uy, uz};
}

// Velocity and gradient of the same expansion. Column m of the gradient:
//   d_m A + e_m x B + d x C_m + 3 q5 c_m, with
//   A = -3 q5 (M x d + aD) + 15 q7 (d x v - b) + d x (52.5 q9 q - 7.5 q7 tr Q),  (q_k = d.P_k)
//   B = w - 3 q5 v - q3 M,  C_m = -3 q5 D_(.m) - 15 q7 P_(.m),  c_m = (Q_zym - Q_yzm, Q_xzm - Q_zxm, Q_yxm -
//   Q_xym).
EDDY_KERNEL_CLONES glm::vec3 farVelocityGradient(const float* __restrict t, std::size_t n,
                                                 const glm::vec3& at, glm::mat3& g) {
  const float ax = at.x, ay = at.y, az = at.z;
  float ux = 0, uy = 0, uz = 0;
  float gxx = 0, gxy = 0, gxz = 0, gyx = 0, gyy = 0, gyz = 0, gzx = 0, gzy = 0,
        gzz = 0;  // g<a><b> = du_a/dx_b
#pragma omp simd reduction(+ : ux, uy, uz, gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz)
  for (std::size_t i = 0; i < n; ++i) {
    const float dx = ax - F(kCx), dy = ay - F(kCy), dz = az - F(kCz);
    const float q1 = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz + F(kE2));
    const float q2 = q1 * q1, q3 = q1 * q2, q5 = q3 * q2, q7 = q5 * q2, q9 = q7 * q2;
    const float mx = F(kMx), my = F(kMy), mz = F(kMz);
    const float dxx = F(kD + 0), dxy = F(kD + 1), dxz = F(kD + 2);
    const float dyx = F(kD + 3), dyy = F(kD + 4), dyz = F(kD + 5);
    const float dzx = F(kD + 6), dzy = F(kD + 7), dzz = F(kD + 8);
    const float vx = dxx * dx + dxy * dy + dxz * dz;
    const float vy = dyx * dx + dyy * dy + dyz * dz;
    const float vz = dzx * dx + dzy * dy + dzz * dz;
    const float Qxxx = F(kQ + 0), Qxxy = F(kQ + 1), Qxxz = F(kQ + 2), Qxyy = F(kQ + 3), Qxyz = F(kQ + 4),
                Qxzz = F(kQ + 5);
    const float Qyxx = F(kQ + 6), Qyxy = F(kQ + 7), Qyxz = F(kQ + 8), Qyyy = F(kQ + 9), Qyyz = F(kQ + 10),
                Qyzz = F(kQ + 11);
    const float Qzxx = F(kQ + 12), Qzxy = F(kQ + 13), Qzxz = F(kQ + 14), Qzyy = F(kQ + 15), Qzyz = F(kQ + 16),
                Qzzz = F(kQ + 17);
    const float pxx = Qxxx * dx + Qxxy * dy + Qxxz * dz;
    const float pxy = Qxxy * dx + Qxyy * dy + Qxyz * dz;
    const float pxz = Qxxz * dx + Qxyz * dy + Qxzz * dz;
    const float pyx = Qyxx * dx + Qyxy * dy + Qyxz * dz;
    const float pyy = Qyxy * dx + Qyyy * dy + Qyyz * dz;
    const float pyz = Qyxz * dx + Qyyz * dy + Qyzz * dz;
    const float pzx = Qzxx * dx + Qzxy * dy + Qzxz * dz;
    const float pzy = Qzxy * dx + Qzyy * dy + Qzyz * dz;
    const float pzz = Qzxz * dx + Qzyz * dy + Qzzz * dz;
    const float qx = dx * pxx + dy * pxy + dz * pxz;
    const float qy = dx * pyx + dy * pyy + dz * pyz;
    const float qz = dx * pzx + dy * pzy + dz * pzz;
    const float tx = F(kT + 0), ty = F(kT + 1), tz = F(kT + 2);
    const float c7 = -7.5f * q7, c5 = 1.5f * q5, c3 = 3.0f * q5;
    const float wx = c7 * qx + c5 * tx, wy = c7 * qy + c5 * ty, wz = c7 * qz + c5 * tz;
    const float Wx = wx - c3 * vx, Wy = wy - c3 * vy, Wz = wz - c3 * vz;  // w - 3 q5 v
    const float bx = pzy - pyz, by = pxz - pzx, bz = pyx - pxy;
    const float mdx = my * dz - mz * dy + F(kAD + 0), mdy = mz * dx - mx * dz + F(kAD + 1),
                mdz = mx * dy - my * dx + F(kAD + 2);  // M x d + aD
    ux += q3 * mdx + (dy * Wz - dz * Wy) + c3 * bx;
    uy += q3 * mdy + (dz * Wx - dx * Wz) + c3 * by;
    uz += q3 * mdz + (dx * Wy - dy * Wx) + c3 * bz;
    // A
    const float h9 = 52.5f * q9, h7 = 7.5f * q7, f7 = 15.0f * q7;
    const float sx = h9 * qx - h7 * tx, sy = h9 * qy - h7 * ty, sz = h9 * qz - h7 * tz;
    const float Ax = -c3 * mdx + f7 * ((dy * vz - dz * vy) - bx) + (dy * sz - dz * sy);
    const float Ay = -c3 * mdy + f7 * ((dz * vx - dx * vz) - by) + (dz * sx - dx * sz);
    const float Az = -c3 * mdz + f7 * ((dx * vy - dy * vx) - bz) + (dx * sy - dy * sx);
    // B
    const float Bx = Wx - q3 * mx, By = Wy - q3 * my, Bz = Wz - q3 * mz;
    // C_m (m = x, y, z) and column sums.
    const float cxx = -c3 * dxx - f7 * pxx, cyx = -c3 * dyx - f7 * pyx, czx = -c3 * dzx - f7 * pzx;  // C_x
    const float cxy = -c3 * dxy - f7 * pxy, cyy = -c3 * dyy - f7 * pyy, czy = -c3 * dzy - f7 * pzy;  // C_y
    const float cxz = -c3 * dxz - f7 * pxz, cyz = -c3 * dyz - f7 * pyz, czz = -c3 * dzz - f7 * pzz;  // C_z
    // column x: d_x A + e_x x B + d x C_x + 3 q5 c_x, e_x x B = (0, -Bz, By)
    gxx += dx * Ax + (dy * czx - dz * cyx) + c3 * (Qzxy - Qyxz);
    gyx += dx * Ay - Bz + (dz * cxx - dx * czx) + c3 * (Qxxz - Qzxx);
    gzx += dx * Az + By + (dx * cyx - dy * cxx) + c3 * (Qyxx - Qxxy);
    // column y: e_y x B = (Bz, 0, -Bx)
    gxy += dy * Ax + Bz + (dy * czy - dz * cyy) + c3 * (Qzyy - Qyyz);
    gyy += dy * Ay + (dz * cxy - dx * czy) + c3 * (Qxyz - Qzxy);
    gzy += dy * Az - Bx + (dx * cyy - dy * cxy) + c3 * (Qyxy - Qxyy);
    // column z: e_z x B = (-By, Bx, 0)
    gxz += dz * Ax - By + (dy * czz - dz * cyz) + c3 * (Qzyz - Qyzz);
    gyz += dz * Ay + Bx + (dz * cxz - dx * czz) + c3 * (Qxzz - Qzxz);
    gzz += dz * Az + (dx * cyz - dy * cxz) + c3 * (Qyxz - Qxyz);
#undef F
  }
  g = glm::mat3(glm::vec3(gxx, gyx, gzx), glm::vec3(gxy, gyy, gzy), glm::vec3(gxz, gyz, gzz));
  return {ux, uy, uz};
}

// Per-thread-chunk scratch for one target block's interaction lists.
struct Scratch {
  kernels::SourceBuffers near;
  std::vector<std::uint32_t> farCells, nearLeaves, stack;
  std::vector<float> far;
};

}  // namespace

void TreecodeSolver::order(std::span<const glm::vec3> points, std::vector<std::uint32_t>& perm) {
  std::vector<std::uint64_t> codes;
  mortonOrder(points, codes, perm);
}

void TreecodeSolver::build(const Vortons& src) {
  const std::size_t n = src.size();
  const CoreKind core = options_.core;
  const std::uint32_t leafSize = std::uint32_t(std::max(1, options_.leafSize));
  mortonOrder(src.position, codes_, perm_);
  packed_.resize(n);
  parallel::forEach(
      0, n, [&](std::size_t i) { packed_.set(i, core, src, perm_[i]); }, 1024);

  // Top-down, one level at a time: child ranges by binary search on the next Morton digit.
  nodes_.clear();
  levelStart_.assign(1, 0);
  nodes_.push_back({0, std::uint32_t(n), 0, 0, 0});
  std::vector<std::array<std::uint32_t, 9>> splits;
  std::vector<char> leaf;
  for (int level = 0;; ++level) {
    const std::size_t b = levelStart_.back(), e = nodes_.size();
    if (b == e) break;
    splits.resize(e - b);
    leaf.resize(e - b);
    parallel::forEach(b, e, [&](std::size_t i) {
      const Node& node = nodes_[i];
      leaf[i - b] = node.end - node.begin <= leafSize || level >= kMortonBits;  // 21 levels resolve the keys
      if (leaf[i - b]) return;
      auto& sp = splits[i - b];
      sp[0] = node.begin;
      sp[8] = node.end;
      const int shift = 3 * (kMortonBits - 1 - level);
      for (std::uint32_t d = 1; d < 8; ++d) {
        sp[d] = std::uint32_t(std::partition_point(codes_.begin() + sp[d - 1], codes_.begin() + node.end,
                                                   [&](std::uint64_t c) { return ((c >> shift) & 7) < d; }) -
                              codes_.begin());
      }
    });
    for (std::size_t i = b; i < e; ++i) {
      if (leaf[i - b]) continue;
      const auto& sp = splits[i - b];
      const std::uint32_t first = std::uint32_t(nodes_.size());
      std::uint8_t count = 0;
      for (int d = 0; d < 8; ++d) {
        if (sp[d + 1] > sp[d]) {
          nodes_.push_back({sp[d], sp[d + 1], 0, 0, std::uint8_t(level + 1)});
          ++count;
        }
      }
      nodes_[i].firstChild = first;
      nodes_[i].childCount = count;
    }
    levelStart_.push_back(std::uint32_t(e));
  }
  levelStart_.back() = std::uint32_t(nodes_.size());

  // Bottom-up moments, one level at a time (parallel within a level).
  std::vector<Moments> moments(nodes_.size());
  for (std::size_t l = levelStart_.size() - 1; l-- > 0;) {
    parallel::forEach(levelStart_[l], levelStart_[l + 1], [&](std::size_t i) {
      const Node& node = nodes_[i];
      if (node.childCount == 0) {
        leafMoments(packed_, core, node.begin, node.end, moments[i]);
      } else {
        mergeMoments(&moments[node.firstChild], node.childCount, moments[i]);
      }
    });
  }
  cells_.resize(nodes_.size() * kCellFields);
  radius_.resize(nodes_.size());
  deltaMax_.resize(nodes_.size());
  std::size_t leaves = 0;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    writeCell(moments[i], core, &cells_[i * kCellFields]);
    radius_[i] = float(moments[i].radius);
    deltaMax_[i] = float(std::sqrt(moments[i].d2max));
    leaves += nodes_[i].childCount == 0;
  }
  stats_.nodes = nodes_.size();
  stats_.leaves = leaves;
  stats_.depth = levelStart_.size() - 1;
}

void TreecodeSolver::computeVelocity(const Vortons& src, std::span<const glm::vec3> at,
                                     std::span<glm::vec3> velocity, std::span<glm::mat3> gradient) {
  const bool withGradient = !gradient.empty();
  stats_ = {};
  if (src.empty()) {
    std::fill(velocity.begin(), velocity.end(), glm::vec3(0.0f));
    std::fill(gradient.begin(), gradient.end(), glm::mat3(0.0f));
    return;
  }
  const auto t0 = Clock::now();
  build(src);
  stats_.buildMs = msSince(t0);
  const auto t1 = Clock::now();

  // Targets in Morton order: the sources' own order when they are the sources.
  const bool self = at.data() == src.position.data() && at.size() == src.size();
  if (!self) order(at, tperm_);
  const std::vector<std::uint32_t>& tp = self ? perm_ : tperm_;

  const CoreKind core = options_.core;
  const float theta2 = options_.theta * options_.theta;
  const bool gaussian = core == CoreKind::Gaussian;
  const std::size_t blocks = (at.size() + kBlock - 1) / kBlock;
  std::vector<std::uint32_t> nearCount(blocks), farCount(blocks);
  parallel::forRange(0, blocks, [&](std::size_t bb, std::size_t be) {
    Scratch s;
    for (std::size_t blk = bb; blk < be; ++blk) {
      const std::size_t tb = blk * kBlock, te = std::min(at.size(), tb + kBlock);
      Box box;
      for (std::size_t r = tb; r < te; ++r) box.add(at[tp[r]]);
      const glm::vec3 mid = 0.5f * (box.lo + box.hi), half = 0.5f * (box.hi - box.lo);
      // Interaction lists by depth-first descent (children in Morton order: the order is fixed by the tree).
      s.farCells.clear();
      s.nearLeaves.clear();
      std::size_t nearSize = 0;
      s.stack.assign(1, 0);
      while (!s.stack.empty()) {
        const std::uint32_t i = s.stack.back();
        s.stack.pop_back();
        const Node& node = nodes_[i];
        const float* cell = &cells_[std::size_t(i) * kCellFields];
        const glm::vec3 gap =
            glm::max(glm::abs(glm::vec3(cell[kCx], cell[kCy], cell[kCz]) - mid) - half, 0.0f);
        const float dist2 = gap.x * gap.x + gap.y * gap.y + gap.z * gap.z;
        const float r = radius_[i];
        bool far = 4.0f * r * r < theta2 * dist2 && node.end - node.begin >= kDirectBelow &&
                   dist2 > kMinFarDistance2;
        if (far && gaussian) {
          const float clear = std::sqrt(dist2) - r;  // distance from the block to the cell's nearest vorton
          far = clear >= kGaussianFarCores * deltaMax_[i];
        }
        if (far) {
          s.farCells.push_back(i);
        } else if (node.childCount == 0) {
          s.nearLeaves.push_back(i);
          nearSize += node.end - node.begin;
        } else {
          for (int c = node.childCount; c-- > 0;) s.stack.push_back(node.firstChild + c);
        }
      }
      // Near vortons gathered contiguously (leaves are contiguous runs of the Morton-ordered buffers).
      if (s.near.size() < nearSize) s.near.resize(nearSize);
      for (auto [dst, from] : {std::pair{&s.near.x, &packed_.x},
                               {&s.near.y, &packed_.y},
                               {&s.near.z, &packed_.z},
                               {&s.near.sx, &packed_.sx},
                               {&s.near.sy, &packed_.sy},
                               {&s.near.sz, &packed_.sz},
                               {&s.near.c, &packed_.c}}) {
        float* out = dst->data();
        for (const std::uint32_t leaf : s.nearLeaves) {
          out = std::copy(from->begin() + nodes_[leaf].begin, from->begin() + nodes_[leaf].end, out);
        }
      }
      // Far cells field-major, so the far loop reads each field with unit stride; written field by field so
      // the stores stream (the cell rows stay in cache).
      const std::size_t nf = s.farCells.size();
      if (s.far.size() < nf * kCellFields) s.far.resize(nf * kCellFields);
      for (int f = 0; f < kCellFields; ++f) {
        float* out = s.far.data() + std::size_t(f) * nf;
        for (std::size_t c = 0; c < nf; ++c) out[c] = cells_[std::size_t(s.farCells[c]) * kCellFields + f];
      }
      nearCount[blk] = std::uint32_t(nearSize);
      farCount[blk] = std::uint32_t(nf);
      const kernels::SourceView nearView = s.near.view(0, nearSize);
      for (std::size_t r = tb; r < te; ++r) {
        const std::uint32_t ti = tp[r];
        const glm::vec3 x = at[ti];
        if (withGradient) {
          glm::mat3 gn, gf;
          const glm::vec3 un = kernels::directVelocityGradient(core, nearView, x, gn);
          const glm::vec3 uf = farVelocityGradient(s.far.data(), nf, x, gf);
          velocity[ti] = un + uf;
          gradient[ti] = gn + gf;
        } else {
          velocity[ti] = kernels::directVelocity(core, nearView, x) + farVelocity(s.far.data(), nf, x);
        }
      }
    }
  });
  stats_.evaluateMs = msSince(t1);
  double nearSum = 0, farSum = 0;
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const double targets = double(std::min(at.size(), (blk + 1) * kBlock) - blk * kBlock);
    nearSum += nearCount[blk] * targets;
    farSum += farCount[blk] * targets;
  }
  stats_.nearPerTarget = at.empty() ? 0 : nearSum / double(at.size());
  stats_.farPerTarget = at.empty() ? 0 : farSum / double(at.size());
}

}  // namespace eddy
