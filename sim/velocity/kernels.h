// Regularized Biot-Savart cores as branch-free inline functions that vectorize inside `omp simd` loops.
//
// A vorton j of strength alpha_j = omega_j V_j (m^3/s) and core radius delta_j induces at x, r = x - x_j,
//   u(x)            = 1/(4 pi) alpha_j x r K(r^2, delta_j^2)
//   du/dx_b (col b) = 1/(4 pi) [(alpha_j x e_b) K + (alpha_j x r) r_b L],   L = K'(|r|) / |r|.
// Every core returns K (1/m^3) and L (1/m^5), finite for r = 0 (alpha x r = 0 there, so coincident points add
// nothing) and tending to the singular law K = 1/r^3, L = -3/r^5 far from the core. Cores:
//   Rosenhead-Moore (low order, algebraic):  K = q^(-3/2), L = -3 q^(-5/2), q = r^2 + delta^2.
//     Its error against the singular law falls only as 1.5 delta^2 / r^2.
//   Gaussian (high order, the curl of a Gaussian vorticity blob):  K = g(rho) / r^3, rho = r / delta,
//     g(rho) = erf(rho/sqrt2) - sqrt(2/pi) rho exp(-rho^2/2); equals the singular law to 1e-7 beyond 6 delta.
//     Evaluated from its Taylor series for rho < 1 and from an erf approximation (Abramowitz-Stegun 7.1.26,
//     1.5e-7 absolute) beyond, so the relative error of K and L is below about 1e-6 everywhere (float).
// Cost per pair: Rosenhead-Moore one sqrt and one divide; Gaussian two sqrt-class operations, two divides,
// one exp and two 9-term polynomials (both branches are evaluated and blended, as SIMD lanes must).
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "sim/velocity/velocity_solver.h"
#include "sim/vortons.h"

#define EDDY_ALWAYS_INLINE inline __attribute__((always_inline))

namespace eddy::kernels {

struct CoreValue {
  float k, l;  // 1/m^3, 1/m^5
};

constexpr float kInv4Pi = 0.0795774715459476679f;      // 1 / (4 pi)
constexpr float kSqrt2OverPi = 0.797884560802865356f;  // sqrt(2 / pi)

// exp(x) for x <= 0 (clamped below at -87, where it underflows to ~1.6e-38), relative error ~2e-7; no calls,
// no branches, so it vectorizes where std::exp (without -ffast-math) does not.
EDDY_ALWAYS_INLINE float expNonPositive(float x) {
  x = x < -87.0f ? -87.0f : x;
  const float t = x * 1.44269504088896341f;
  const float n = (t + 12582912.0f) - 12582912.0f;  // round to nearest integer: 1.5 * 2^23 trick
  float r = x - n * 0.693145751953125f;             // Cody-Waite: ln2 split in an exact high part ...
  r = r - n * 1.428606765330187e-06f;               // ... and the remainder
  float p = 1.0f / 5040.0f;
  p = p * r + 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  // 2^n, n in [-126, 0]; unsigned: GCC 12 does not vectorize the bit_cast of a signed shift.
  const std::uint32_t bits = std::uint32_t(static_cast<std::int32_t>(n) + 127) << 23;
  return p * std::bit_cast<float>(bits);
}

// Rosenhead-Moore from q = r^2 + delta^2 (> 0).
EDDY_ALWAYS_INLINE CoreValue rosenheadMoore(float r2, float delta2) {
  const float inv = 1.0f / std::sqrt(r2 + delta2);
  const float inv2 = inv * inv;
  const float k = inv2 * inv;
  return {k, -3.0f * k * inv2};
}
EDDY_ALWAYS_INLINE float rosenheadMooreK(float r2, float delta2) {
  const float inv = 1.0f / std::sqrt(r2 + delta2);
  return inv * inv * inv;
}

// Gaussian from r^2 and 1/delta (the form the loops pack per source: it saves a divide per pair).
EDDY_ALWAYS_INLINE CoreValue gaussianInv(float r2, float invDelta) {
  const float invD2 = invDelta * invDelta;
  const float norm = kSqrt2OverPi * invD2 * invDelta;  // sqrt(2/pi) / delta^3
  const float rho2 = r2 * invD2;
  // Both forms are evaluated (SIMD lanes must), each with rho^2 clamped to its own range so that neither
  // overflows nor divides by zero, then one is selected. The selects need -fno-trapping-math (set for the
  // velocity sources in CMakeLists.txt): without it GCC 12 will not if-convert float compares, and std::fmin
  // / std::fmax do not vectorize here either.
  const bool inner = rho2 < 1.0f;
  const float rho2s = inner ? rho2 : 1.0f;
  // Near the centre: K = norm sum a_n rho^2n, L = norm / delta^2 sum b_n rho^2n (b_n = 2 (n+1) a_(n+1)),
  // a_n = (-1)^n / ((2n+3) 2^n n!); 9 terms reach 3e-8 relative at rho = 1.
  float ks = 5.099010547e-09f;
  ks = ks * rho2s - 9.118230626e-08f;
  ks = ks * rho2s + 1.446759259e-06f;
  ks = ks * rho2s - 2.003205128e-05f;
  ks = ks * rho2s + 2.367424242e-04f;
  ks = ks * rho2s - 2.314814815e-03f;
  ks = ks * rho2s + 1.785714286e-02f;
  ks = ks * rho2s - 1.000000000e-01f;
  ks = ks * rho2s + 3.333333333e-01f;
  float ls = -4.613390495e-09f;
  ls = ls * rho2s + 8.158416876e-08f;
  ls = ls * rho2s - 1.276552288e-06f;
  ls = ls * rho2s + 1.736111111e-05f;
  ls = ls * rho2s - 2.003205128e-04f;
  ls = ls * rho2s + 1.893939394e-03f;
  ls = ls * rho2s - 1.388888889e-02f;
  ls = ls * rho2s + 7.142857143e-02f;
  ls = ls * rho2s - 2.000000000e-01f;
  // Away from it: g = 1 - erfc(x) - sqrt(2/pi) rho e, x = rho / sqrt2, e = exp(-rho^2/2), erfc from
  // A&S 7.1.26.
  const float rho2f = inner ? 1.0f : rho2;
  const float rho = std::sqrt(rho2f);
  const float invR = invDelta / rho;
  const float e = expNonPositive(-0.5f * rho2f);
  const float t = 1.0f / (1.0f + 0.231641888f * rho);  // p = 0.3275911 applied to x = rho / sqrt2
  float poly = 1.061405429f;
  poly = poly * t - 1.453152027f;
  poly = poly * t + 1.421413741f;
  poly = poly * t - 0.284496736f;
  poly = poly * t + 0.254829592f;
  poly = poly * t;
  const float g = (1.0f - poly * e) - kSqrt2OverPi * rho * e;
  const float invR2 = invR * invR;
  const float kf = g * invR2 * invR;
  const float lf = (norm * e - 3.0f * kf) * invR2;
  const float ki = norm * ks, li = norm * invD2 * ls;
  return {inner ? ki : kf, inner ? li : lf};
}

// Scalar entry points for callers outside the hot loops (delta^2 > 0; the Gaussian with delta = 0 would be
// the singular law, which no core here provides).
EDDY_ALWAYS_INLINE CoreValue gaussian(float r2, float delta2) {
  return gaussianInv(r2, 1.0f / std::sqrt(delta2));
}

// K and L for any core, dispatched at run time (one switch per call: not for per-pair use in hot loops).
CoreValue evaluateCore(CoreKind core, float r2, float delta2);

// Smallest delta^2 the solvers use: a zero core radius would make K infinite at coincident points.
constexpr float kMinDelta2 = 1e-12f;

// Sources packed for the loops: position (m), s = omega V / (4 pi) (m^3/s), and the core's per-source
// constant c (Rosenhead-Moore: delta^2; Gaussian: 1/delta).
struct SourceView {
  const float *x, *y, *z, *sx, *sy, *sz, *c;
  std::size_t n;
};

struct SourceBuffers {
  std::vector<float> x, y, z, sx, sy, sz, c;
  void resize(std::size_t n) {
    for (auto* v : {&x, &y, &z, &sx, &sy, &sz, &c}) v->resize(n);
  }
  std::size_t size() const { return x.size(); }
  // Writes vorton j of `src` into slot i.
  void set(std::size_t i, CoreKind core, const Vortons& src, std::size_t j) {
    x[i] = src.position[j].x;
    y[i] = src.position[j].y;
    z[i] = src.position[j].z;
    const float w = src.volume[j] * kInv4Pi;
    sx[i] = src.vorticity[j].x * w;
    sy[i] = src.vorticity[j].y * w;
    sz[i] = src.vorticity[j].z * w;
    float d2 = src.radius[j] * src.radius[j];
    d2 = d2 < kMinDelta2 ? kMinDelta2 : d2;
    c[i] = core == CoreKind::RosenheadMoore ? d2 : 1.0f / std::sqrt(d2);
  }
  SourceView view(std::size_t begin, std::size_t end) const {
    return {x.data() + begin,  y.data() + begin,  z.data() + begin, sx.data() + begin,
            sy.data() + begin, sz.data() + begin, c.data() + begin, end - begin};
  }
  SourceView view() const { return view(0, size()); }
};

// The direct-sum loops of direct_sum.h compiled in direct_solver.cpp with runtime dispatch (an AVX2/FMA clone
// where the CPU has it, SSE2 otherwise), for one target; one switch on the core per call.
glm::vec3 directVelocity(CoreKind core, const SourceView& p, const glm::vec3& at);
glm::vec3 directVelocityGradient(CoreKind core, const SourceView& p, const glm::vec3& at, glm::mat3& g);

}  // namespace eddy::kernels
