// The direct-sum inner loops shared by the direct solver and the treecode's near field: one target against a
// structure-of-arrays run of sources, one loop per core, written so GCC vectorizes them (`omp simd`
// reductions; include only from files compiled with -fopenmp-simd -fno-math-errno). Each sum runs in source
// order, so a target's result depends only on the sources and their order, never on threads.
#pragma once

#include <cmath>
#include <cstddef>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "sim/velocity/kernels.h"

namespace eddy::kernels {

template <CoreKind Core>
EDDY_ALWAYS_INLINE CoreValue coreKL(float r2, float c) {
  if constexpr (Core == CoreKind::RosenheadMoore) {
    return rosenheadMoore(r2, c);
  } else {
    return gaussianInv(r2, c);
  }
}

template <CoreKind Core>
EDDY_ALWAYS_INLINE float coreK(float r2, float c) {
  if constexpr (Core == CoreKind::RosenheadMoore) {
    return rosenheadMooreK(r2, c);
  } else {
    return gaussianInv(r2, c).k;  // the compiler drops L's arithmetic
  }
}

// Velocity at (ax, ay, az).
template <CoreKind Core>
EDDY_ALWAYS_INLINE glm::vec3 sumVelocity(const SourceView& p, float ax, float ay, float az) {
  // Locals: GCC does not vectorize loops that load struct members (glm components, the view's pointers).
  const float* __restrict px = p.x;
  const float* __restrict py = p.y;
  const float* __restrict pz = p.z;
  const float* __restrict psx = p.sx;
  const float* __restrict psy = p.sy;
  const float* __restrict psz = p.sz;
  const float* __restrict pc = p.c;
  const std::size_t n = p.n;
  float ux = 0, uy = 0, uz = 0;
#pragma omp simd reduction(+ : ux, uy, uz)
  for (std::size_t j = 0; j < n; ++j) {
    const float rx = ax - px[j], ry = ay - py[j], rz = az - pz[j];
    const float k = coreK<Core>(rx * rx + ry * ry + rz * rz, pc[j]);
    ux += (psy[j] * rz - psz[j] * ry) * k;
    uy += (psz[j] * rx - psx[j] * rz) * k;
    uz += (psx[j] * ry - psy[j] * rx) * k;
  }
  return {ux, uy, uz};
}

// Velocity and gradient (column b = du/dx_b) at (ax, ay, az).
template <CoreKind Core>
EDDY_ALWAYS_INLINE glm::vec3 sumVelocityGradient(const SourceView& p, float ax, float ay, float az,
                                                 glm::mat3& g) {
  const float* __restrict px = p.x;
  const float* __restrict py = p.y;
  const float* __restrict pz = p.z;
  const float* __restrict psx = p.sx;
  const float* __restrict psy = p.sy;
  const float* __restrict psz = p.sz;
  const float* __restrict pc = p.c;
  const std::size_t n = p.n;
  float ux = 0, uy = 0, uz = 0;
  float gxx = 0, gxy = 0, gxz = 0, gyx = 0, gyy = 0, gyz = 0, gzx = 0, gzy = 0;  // g<a><b> = du_a/dx_b
  float ax_ = 0, ay_ = 0, az_ = 0;  // sum s K: the (s x e_b) K part of every column, added once at the end
#pragma omp simd reduction(+ : ux, uy, uz, gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, ax_, ay_, az_)
  for (std::size_t j = 0; j < n; ++j) {
    const float rx = ax - px[j], ry = ay - py[j], rz = az - pz[j];
    const CoreValue kl = coreKL<Core>(rx * rx + ry * ry + rz * rz, pc[j]);
    const float k = kl.k, l = kl.l;
    const float sx = psx[j], sy = psy[j], sz = psz[j];
    const float cx = sy * rz - sz * ry, cy = sz * rx - sx * rz, cz = sx * ry - sy * rx;
    ux += cx * k;
    uy += cy * k;
    uz += cz * k;
    ax_ += sx * k;
    ay_ += sy * k;
    az_ += sz * k;
    const float lx = rx * l, ly = ry * l, lz = rz * l;
    gxx += cx * lx;
    gyx += cy * lx;
    gzx += cz * lx;
    gxy += cx * ly;
    gyy += cy * ly;
    gzy += cz * ly;
    gxz += cx * lz;
    gyz += cy * lz;
  }
  // (s x r) r_b L summed above; s x e_x = (0, sz, -sy), s x e_y = (-sz, 0, sx), s x e_z = (sy, -sx, 0) times
  // K from the sums of s K. Every pair's field is divergence-free (div (K s x r) = K' r.(s x r) / |r| = 0),
  // so the trace is zero and du_z/dz = -(du_x/dx + du_y/dy).
  gyx += az_;
  gzx -= ay_;
  gxy -= az_;
  gzy += ax_;
  gxz += ay_;
  gyz -= ax_;
  const float gzz = -(gxx + gyy);
  g = glm::mat3(glm::vec3(gxx, gyx, gzx), glm::vec3(gxy, gyy, gzy), glm::vec3(gxz, gyz, gzz));
  return {ux, uy, uz};
}

}  // namespace eddy::kernels
