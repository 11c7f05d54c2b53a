// The liquid's emitters (liquid.model = flip): regions the liquid fills at step 0, as particles on a lattice
// of half the liquid's cell size aligned with its cells (8 to a cell), each carrying the liquid's density
// excess over the air, a volume of (h/2)^3 and no vorticity.
//
// liquid_box  {min, max, velocity, jitter}   the particles inside the box
// liquid_ball {center, radius, scale, velocity, jitter}   the particles inside the ball, or with `scale`
//   (per axis, default [1, 1, 1]) the ellipsoid of semi-axes radius * scale
//
// Particles that would start inside a solid (a container's wall, a body) are left out, so a box may fill a
// container up to a level. `jitter` (fraction of the particle spacing, default 0) displaces each particle by
// a seeded random offset; `velocity` (m/s, default 0) is the region's initial velocity.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "sim/budgets.h"
#include "sim/liquid/flip_solver.h"
#include "sim/vortons.h"

namespace eddy {

bool isLiquidEmitter(const nlohmann::json& emitter);

struct LiquidEmission {
  LiquidDomain domain;
  float densityExcess = 999.0f;                  // kg/m^3 over the air
  std::function<float(const glm::vec3&)> solid;  // the solids' signed distance (m), may be empty
};

// Appends every liquid emitter's particles to `out` and their velocities to `velocity`. Throws InputError
// naming the file and emitters[i].field when a region reaches outside the liquid's box (liquid.domain_min /
// liquid.domain_max), when it holds no particle outside the solids, or when the particles would exceed the
// budget.
void emitLiquid(const nlohmann::json& emitters, const std::string& file, const LiquidEmission& emission,
                std::uint64_t seed, const ParticleBudget& budget, Vortons& out,
                std::vector<glm::vec3>& velocity);

}  // namespace eddy
