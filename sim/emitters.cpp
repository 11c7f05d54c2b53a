#include "sim/emitters.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/liquid/liquid_emitters.h"

namespace eddy {
namespace {

constexpr int kMaxEmitterVortons = 2'000'000;

// Refuses an emitter whose `count` vortons would take the scene past the budget.
void checkBudget(std::size_t have, double count, const ParticleBudget& budget, const std::string& file,
                 const std::string& field) {
  if (double(have) + count <= double(budget.maxVortons)) return;
  throw InputError(
      describe(file, field,
               "this emitter would make about " + std::to_string(std::llround(count)) +
                   " vortons, taking the scene to " + std::to_string(std::llround(double(have) + count)) +
                   ", more than the budget of " + std::to_string(budget.maxVortons) +
                   " vortons for all emitters and operations together; use fewer or coarser emitters (" +
                   kRaiseVortonBudget + ")"));
}

// Two unit vectors completing axis to a right-handed frame (e1 x e2 = axis).
void basis(const glm::vec3& axis, glm::vec3& e1, glm::vec3& e2) {
  const glm::vec3 helper = std::abs(axis.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  e1 = glm::normalize(glm::cross(helper, axis));
  e2 = glm::cross(axis, e1);
}

}  // namespace

void emit(const VortexRing& ring, Vortons& out) {
  const glm::vec3 axis = glm::normalize(ring.axis);
  glm::vec3 e1, e2;
  basis(axis, e1, e2);
  const double R = ring.ringRadius, a = ring.coreRadius;
  const double cutoff = 2.0 * a;
  // Lattice spacing d so that (2 pi R / d) rings of (pi cutoff^2 / d^2) points make about N vortons.
  const double d = std::cbrt(2.0 * std::numbers::pi * R * std::numbers::pi * cutoff * cutoff / ring.vortons);
  const int nPhi = std::max(8, int(std::lround(2.0 * std::numbers::pi * R / d)));
  const int half = std::max(1, int(std::ceil(cutoff / d)));
  // Cross-section samples (u along the ring's radial direction, v along the axis) and their weights.
  struct Sample {
    double u, v, w;
  };
  std::vector<Sample> section;
  double sum = 0.0;
  for (int iu = -half; iu <= half; ++iu) {
    for (int iv = -half; iv <= half; ++iv) {
      const double u = iu * d, v = iv * d, s2 = u * u + v * v;
      if (s2 > cutoff * cutoff) continue;
      const double w = std::exp(-s2 / (a * a));
      section.push_back({u, v, w});
      sum += w;
    }
  }
  const double dPhi = 2.0 * std::numbers::pi / nPhi;
  for (int k = 0; k < nPhi; ++k) {
    const double phi = k * dPhi;
    const glm::vec3 radial = float(std::cos(phi)) * e1 + float(std::sin(phi)) * e2;
    const glm::vec3 tangent = glm::cross(axis, radial);  // with axis, makes the ring move along +axis
    for (const Sample& s : section) {
      // Cross-section circulation sum(omega dA) = Gamma exactly: omega dA = Gamma * w / sum.
      const double dA = d * d;
      const double omega = ring.circulation * s.w / (sum * dA);
      const double arc =
          (R + s.u) * dPhi;  // the volume element of a torus grows with the distance from the axis
      const glm::vec3 x = ring.center + float(R + s.u) * radial + float(s.v) * axis;
      out.add(x, float(omega) * tangent, float(d), float(dA * arc), ring.densityExcess);
    }
  }
}

void emit(const DensityBall& ball, Vortons& out, std::uint64_t seed) {
  const double h = ball.spacing;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> offset(-ball.jitter, ball.jitter);
  // Lattice points within half a spacing of the sphere get the fraction of their cell that lies inside
  // (a linear ramp across the cell) as their volume, so the splatted density's iso-surface is the smooth
  // sphere rather than the staircase of whole lattice cells.
  // With a halo, the cells around the ball get ambient vortons too (full cells, the ball's fields times the
  // cell's inside fraction): vorticity can only be made where there are vortons, and the baroclinic source
  // (grad rho x g) lies on both sides of the splatted interface.
  const double outer = ball.radius + ball.halo * h;
  const int n = int(std::ceil(outer / h + 0.5));
  for (int k = -n; k <= n; ++k) {
    for (int j = -n; j <= n; ++j) {
      for (int i = -n; i <= n; ++i) {
        const glm::vec3 lattice = float(h) * glm::vec3(float(i), float(j), float(k));
        const double r = glm::length(lattice);
        const double fraction = std::clamp(0.5 + (ball.radius - r) / h, 0.0, 1.0);
        if (ball.halo > 0.0 ? r > outer : fraction <= 0.0) continue;
        const glm::vec3 jit = ball.jitter > 0.0f ? float(h) * glm::vec3(offset(rng), offset(rng), offset(rng))
                                                 : glm::vec3(0.0f);
        // Without a halo, the rim cells carry the ball's values in their inside fraction of volume.
        const double volume = ball.halo > 0.0 ? h * h * h : fraction * h * h * h;
        const double f = ball.halo > 0.0 ? fraction : 1.0;
        out.add(ball.center + lattice + jit, glm::vec3(0.0f), float(h), float(volume),
                float(f * ball.densityExcess));
        out.temperature.back() = f * ball.temperature;
        out.fuel.back() = f * ball.fuel;
        out.smoke.back() = f * ball.smoke;
      }
    }
  }
}

float emitScene(const nlohmann::json& emitters, const std::string& file, Vortons& out, std::uint64_t seed,
                const ParticleBudget& budget) {
  if (!emitters.is_array())
    throw InputError(describe(file, "emitters", "expected an array of emitter objects"));
  float maxExcess = 0.0f;
  for (std::size_t n = 0; n < emitters.size(); ++n) {
    if (isLiquidEmitter(emitters[n])) continue;  // sim/liquid/liquid_emitters.h
    const std::string prefix = "emitters[" + std::to_string(n) + "]";
    FieldReader r(emitters[n], file, prefix);
    const std::string type = r.text("type", {"vortex_ring", "density_ball", "thermal", "explosion"});
    if (type == "vortex_ring") {
      VortexRing v;
      v.center = r.vec3("center", -1e3, 1e3, std::nullopt, "m");
      const glm::vec3 axis = r.vec3("axis", -1.0, 1.0, v.axis);
      if (glm::length(axis) < 1e-6f) throw InputError(describe(file, prefix + ".axis", "must not be zero"));
      v.axis = axis;
      v.ringRadius = float(r.number("ring_radius", 1e-4, 1e3, std::nullopt, "m"));
      v.coreRadius = float(r.number("core_radius", 1e-5, 1e3, std::nullopt, "m"));
      if (v.coreRadius > 0.5f * v.ringRadius) {
        throw InputError(
            describe(file, prefix + ".core_radius",
                     "must be at most half of ring_radius (" + std::to_string(v.ringRadius) + ")"));
      }
      v.circulation = float(r.number("circulation", -1e4, 1e4, std::nullopt, "m^2/s"));
      v.vortons = r.integer("vortons", 16, kMaxEmitterVortons, v.vortons);
      v.densityExcess = float(r.number("density_excess", -1e4, 1e4, 0.0, "kg/m^3"));
      r.finish();
      // The ring makes about `vortons` (at least 8 rings of one cross-section).
      checkBudget(out.size(), std::max(double(v.vortons), 8.0 * 5.0), budget, file, prefix + ".vortons");
      const std::size_t before = out.size();
      emit(v, out);
      checkBudget(before, double(out.size() - before), budget, file, prefix + ".vortons");
      maxExcess = std::max(maxExcess, std::abs(v.densityExcess));
    } else {
      // density_ball, thermal (a hot ball) and explosion (a ball of fuel, hot enough to ignite at once) are
      // one lattice ball; each requires the field that makes it what it is.
      DensityBall b;
      b.center = r.vec3("center", -1e3, 1e3, std::nullopt, "m");
      b.radius = float(r.number("radius", 1e-4, 1e3, std::nullopt, "m"));
      const bool ball = type == "density_ball", thermal = type == "thermal", explosion = type == "explosion";
      b.densityExcess =
          float(r.number("density_excess", -1e4, 1e4, ball ? std::optional<double>() : 0.0, "kg/m^3"));
      b.temperature = r.number("temperature", thermal ? 1e-3 : 0.0, 1e4,
                               thermal || explosion ? std::optional<double>() : 0.0, "K");
      b.fuel = r.number("fuel", explosion ? 1e-6 : 0.0, 1.0, explosion ? std::optional<double>() : 0.0);
      b.smoke = r.number("smoke", 0.0, 1e3, 0.0, "kg/m^3");
      b.halo = r.number("halo", 0.0, 16.0, ball ? 0.0 : 3.0, "spacings");
      b.spacing = float(r.number("spacing", 1e-5, 1e3, std::nullopt, "m"));
      b.jitter = float(r.number("jitter", 0.0, 0.5, 0.0));
      r.finish();
      const double count = 4.19 * std::pow(b.radius / b.spacing, 3.0);
      if (count > kMaxEmitterVortons) {
        throw InputError(describe(file, prefix + ".spacing",
                                  "would make about " + std::to_string(std::llround(count)) +
                                      " vortons (at most " + std::to_string(kMaxEmitterVortons) +
                                      "); increase spacing to at least " +
                                      std::to_string(b.radius * std::cbrt(4.19 / kMaxEmitterVortons))));
      }
      checkBudget(out.size(), count, budget, file, prefix + ".spacing");
      const std::size_t before = out.size();
      emit(b, out, seed + n);
      checkBudget(before, double(out.size() - before), budget, file, prefix + ".spacing");
      maxExcess = std::max(maxExcess, std::abs(b.densityExcess));
    }
  }
  return maxExcess;
}

}  // namespace eddy
