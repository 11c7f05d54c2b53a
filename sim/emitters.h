// Scene emitters: each reads its own JSON object (through engine's FieldReader, so errors name the file and
// field) and appends vortons.
//
// vortex_ring  {center, axis, ring_radius R, core_radius a, circulation Gamma, vortons N, density_excess}
//   A ring of Gaussian core, omega(s) = Gamma / (pi a^2) exp(-s^2 / a^2) at distance s from the core line,
//   sampled on a square lattice over each cross-section disc s <= 2a, normalized so the cross-section's
//   circulation is exactly Gamma; the ring travels along +axis (right-hand rule).
// density_ball {center, radius, density_excess, spacing, jitter, temperature, fuel, smoke}
//   Vortons on a cubic lattice of the given spacing inside the ball, carrying density, no vorticity;
//   `jitter` (fraction of spacing) displaces each one by a seeded random offset. Temperature (K above
//   ambient), fuel (mass fraction) and smoke (kg/m^3) default to 0. `halo` (in spacings) adds ambient
//   vortons in a shell around the ball, where the baroclinic source outside the interface acts.
// thermal {same keys; temperature required, density_excess 0, halo 3}: a puff of hot fluid released from
//   rest.
// explosion {same keys; fuel required, halo 3}: a ball of fuel, ignited at once when its temperature puts it
// above
//   combustion.ignition_temperature.
#pragma once

#include <cstdint>
#include <string>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "sim/budgets.h"
#include "sim/vortons.h"

namespace eddy {

struct VortexRing {
  glm::vec3 center{0.0f};
  glm::vec3 axis{0.0f, 1.0f, 0.0f};
  float ringRadius = 0.5f;
  float coreRadius = 0.1f;
  float circulation = 1.0f;
  int vortons = 2000;
  float densityExcess = 0.0f;  // carried as a dye (or as real density when gravity acts)
};

struct DensityBall {
  glm::vec3 center{0.0f};
  float radius = 0.25f;
  float densityExcess = 1.0f;
  float spacing = 0.025f;
  float jitter = 0.0f;  // random offset of each vorton, as a fraction of spacing (breaks lattice symmetry)
  double temperature = 0.0;  // K above ambient
  double fuel = 0.0;         // fuel mass fraction
  double smoke = 0.0;        // kg/m^3
  double halo = 0.0;         // ambient vortons this many spacings beyond the radius
};

void emit(const VortexRing& ring, Vortons& out);
void emit(const DensityBall& ball, Vortons& out, std::uint64_t seed = 1);

// Reads the scene's "emitters" array and appends every emitter's vortons. Returns the largest density excess
// any emitter gives (0 if none), which sets the default liquid threshold. Throws InputError naming the
// emitter when the vortons of all emitters together (with those already in `out`) would pass
// budget.maxVortons, before emitting them.
float emitScene(const nlohmann::json& emitters, const std::string& file, Vortons& out, std::uint64_t seed = 1,
                const ParticleBudget& budget = {});

}  // namespace eddy
