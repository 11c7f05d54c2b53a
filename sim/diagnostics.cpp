#include "sim/diagnostics.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/parallel.h"

namespace eddy {
namespace {

// Accumulate in double: sums over 10^4..10^6 vortons lose digits in float.
struct Sums {
  std::array<double, 3> omega{}, impulse{}, angular{}, weighted{}, plain{}, lamb{};
  double energy = 0, enstrophy = 0, maxOmega = 0, weight = 0, mass = 0;
};

void add3(std::array<double, 3>& a, const glm::dvec3& v) {
  a[0] += v.x;
  a[1] += v.y;
  a[2] += v.z;
}

glm::vec3 toVec(const std::array<double, 3>& a, double s) {
  return glm::vec3(float(a[0] * s), float(a[1] * s), float(a[2] * s));
}

}  // namespace

Diagnostics computeDiagnostics(const Vortons& v, std::span<const glm::vec3> velocity, float ambientDensity,
                               const glm::vec3* wallPoint) {
  const Sums s = parallel::reduce(
      std::size_t(0), v.size(), Sums{},
      [&](std::size_t b, std::size_t e) {
        Sums p;
        for (std::size_t i = b; i < e; ++i) {
          const glm::dvec3 x(v.position[i]), w(v.vorticity[i]);
          const double vol = v.volume[i];
          const glm::dvec3 wv = w * vol;
          const glm::dvec3 xw = glm::cross(x, wv);
          add3(p.omega, wv);
          add3(p.impulse, 0.5 * xw);
          add3(p.angular, glm::cross(x, xw) / 3.0);
          if (i < velocity.size()) {
            const glm::dvec3 u(velocity[i]);
            p.energy += glm::dot(u, xw);
            add3(p.lamb, glm::cross(wv, u));
          }
          const double w2 = glm::dot(w, w);
          p.enstrophy += w2 * vol;
          const double wm = std::sqrt(w2);
          p.maxOmega = std::max(p.maxOmega, wm);
          add3(p.weighted, x * (wm * vol));
          add3(p.plain, x);
          p.weight += wm * vol;
          p.mass += double(v.densityExcess[i]) * vol;
        }
        return p;
      },
      [](Sums a, const Sums& b) {
        for (int k = 0; k < 3; ++k) {
          a.omega[k] += b.omega[k];
          a.impulse[k] += b.impulse[k];
          a.angular[k] += b.angular[k];
          a.weighted[k] += b.weighted[k];
          a.plain[k] += b.plain[k];
          a.lamb[k] += b.lamb[k];
        }
        a.energy += b.energy;
        a.enstrophy += b.enstrophy;
        a.maxOmega = std::max(a.maxOmega, b.maxOmega);
        a.weight += b.weight;
        a.mass += b.mass;
        return a;
      },
      2048);
  Diagnostics d;
  d.totalVorticity = toVec(s.omega, 1.0);
  d.linearImpulse = toVec(s.impulse, 1.0);
  d.angularImpulse = toVec(s.angular, 1.0);
  // E = rho0 sum u . ((x - c) x omega) V about the vorticity centroid c: the same as about the origin for a
  // closed solenoidal field (sum omega x u V = 0), and free of the origin's lever arm for one that is not
  // quite (a ring cut by kill_outside, far from the origin), whose estimate would otherwise swing by
  // |c| |sum omega x u V|.
  glm::dvec3 c(0.0);
  if (s.weight > 0) c = glm::dvec3(s.weighted[0], s.weighted[1], s.weighted[2]) / s.weight;
  if (wallPoint) c = glm::dvec3(*wallPoint);
  d.kineticEnergy =
      double(ambientDensity) * (s.energy - glm::dot(c, glm::dvec3(s.lamb[0], s.lamb[1], s.lamb[2])));
  d.enstrophy = s.enstrophy;
  d.maxVorticity = s.maxOmega;
  if (s.weight > 0) {
    d.centroid = toVec(s.weighted, 1.0 / s.weight);
  } else if (!v.empty()) {
    d.centroid = toVec(s.plain, 1.0 / double(v.size()));
  }
  d.mass = s.mass;
  return d;
}

double liquidVolume(const UniformGrid<float>& sdf, const UniformGrid<float>* fluidFraction) {
  if (sdf.empty()) return 0.0;
  const float h = sdf.spacing();
  const float* share =
      fluidFraction && fluidFraction->geometry() == sdf.geometry() ? fluidFraction->data() : nullptr;
  const double inside = parallel::reduce(
      std::size_t(0), sdf.size(), 0.0,
      [&](std::size_t b, std::size_t e) {
        double acc = 0.0;
        for (std::size_t i = b; i < e; ++i)
          acc += std::clamp(0.5f - sdf[i] / h, 0.0f, 1.0f) * (share ? share[i] : 1.0f);
        return acc;
      },
      [](double a, double b) { return a + b; }, 1 << 15);
  return inside * double(h) * double(h) * double(h);
}

}  // namespace eddy
