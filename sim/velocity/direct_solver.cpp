#include "sim/velocity/direct_solver.h"

#include <cmath>
#include <numbers>

#include "engine/parallel.h"

namespace eddy {
namespace {

struct Packed {
  const float *x, *y, *z, *sx, *sy, *sz, *d2;
  std::size_t n;
};

// Runtime dispatch: an AVX2/FMA clone where the CPU has it, SSE2 otherwise; the default build stays portable.
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define EDDY_KERNEL_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define EDDY_KERNEL_CLONES
#endif

// Velocity only. The loop has no branches and no calls but sqrt, so GCC vectorizes it (-fopenmp-simd).
EDDY_KERNEL_CLONES glm::vec3 velocityAt(const Packed& p, const glm::vec3& at) {
  // Locals: GCC does not vectorize loops that load struct members (glm components, Packed's pointers).
  const float ax = at.x, ay = at.y, az = at.z;
  const float* __restrict px = p.x;
  const float* __restrict py = p.y;
  const float* __restrict pz = p.z;
  const float* __restrict psx = p.sx;
  const float* __restrict psy = p.sy;
  const float* __restrict psz = p.sz;
  const float* __restrict pd2 = p.d2;
  const std::size_t n = p.n;
  float ux = 0, uy = 0, uz = 0;
#pragma omp simd reduction(+ : ux, uy, uz)
  for (std::size_t j = 0; j < n; ++j) {
    const float rx = ax - px[j], ry = ay - py[j], rz = az - pz[j];
    const float q = rx * rx + ry * ry + rz * rz + pd2[j];
    const float inv = 1.0f / std::sqrt(q);
    const float k = inv * inv * inv;
    ux += (psy[j] * rz - psz[j] * ry) * k;
    uy += (psz[j] * rx - psx[j] * rz) * k;
    uz += (psx[j] * ry - psy[j] * rx) * k;
  }
  return {ux, uy, uz};
}

// Velocity and gradient: column b of the gradient is (s x e_b) K + (s x r) r_b L with K = q^(-3/2),
// L = -3 K / q, q = |r|^2 + delta^2.
EDDY_KERNEL_CLONES glm::vec3 velocityGradientAt(const Packed& p, const glm::vec3& at, glm::mat3& g) {
  const float ax = at.x, ay = at.y, az = at.z;
  const float* __restrict px = p.x;
  const float* __restrict py = p.y;
  const float* __restrict pz = p.z;
  const float* __restrict psx = p.sx;
  const float* __restrict psy = p.sy;
  const float* __restrict psz = p.sz;
  const float* __restrict pd2 = p.d2;
  const std::size_t n = p.n;
  float ux = 0, uy = 0, uz = 0;
  float gxx = 0, gxy = 0, gxz = 0, gyx = 0, gyy = 0, gyz = 0, gzx = 0, gzy = 0, gzz = 0;  // g<a><b> = du_a/dx_b
#pragma omp simd reduction(+ : ux, uy, uz, gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz)
  for (std::size_t j = 0; j < n; ++j) {
    const float rx = ax - px[j], ry = ay - py[j], rz = az - pz[j];
    const float q = rx * rx + ry * ry + rz * rz + pd2[j];
    const float inv = 1.0f / std::sqrt(q);
    const float k = inv * inv * inv;
    const float l = -3.0f * k * inv * inv;
    const float sx = psx[j], sy = psy[j], sz = psz[j];
    const float cx = sy * rz - sz * ry, cy = sz * rx - sx * rz, cz = sx * ry - sy * rx;
    ux += cx * k;
    uy += cy * k;
    uz += cz * k;
    // s x e_x = (0, sz, -sy), s x e_y = (-sz, 0, sx), s x e_z = (sy, -sx, 0)
    gxx += cx * rx * l;
    gyx += sz * k + cy * rx * l;
    gzx += -sy * k + cz * rx * l;
    gxy += -sz * k + cx * ry * l;
    gyy += cy * ry * l;
    gzy += sx * k + cz * ry * l;
    gxz += sy * k + cx * rz * l;
    gyz += -sx * k + cy * rz * l;
    gzz += cz * rz * l;
  }
  g = glm::mat3(glm::vec3(gxx, gyx, gzx), glm::vec3(gxy, gyy, gzy), glm::vec3(gxz, gyz, gzz));
  return {ux, uy, uz};
}

}  // namespace

void DirectSolver::computeVelocity(const Vortons& src, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                                   std::span<glm::mat3> gradient) {
  const std::size_t n = src.size();
  for (auto* v : {&x_, &y_, &z_, &sx_, &sy_, &sz_, &d2_}) v->resize(n);
  const float scale = float(1.0 / (4.0 * std::numbers::pi));
  for (std::size_t j = 0; j < n; ++j) {
    x_[j] = src.position[j].x;
    y_[j] = src.position[j].y;
    z_[j] = src.position[j].z;
    const glm::vec3 s = src.vorticity[j] * (src.volume[j] * scale);
    sx_[j] = s.x;
    sy_[j] = s.y;
    sz_[j] = s.z;
    d2_[j] = src.radius[j] * src.radius[j];
  }
  const Packed p{x_.data(), y_.data(), z_.data(), sx_.data(), sy_.data(), sz_.data(), d2_.data(), n};
  const bool withGradient = !gradient.empty();
  parallel::forEach(
      0, at.size(),
      [&](std::size_t i) {
        if (withGradient) {
          velocity[i] = velocityGradientAt(p, at[i], gradient[i]);
        } else {
          velocity[i] = velocityAt(p, at[i]);
        }
      },
      16);
}

}  // namespace eddy
