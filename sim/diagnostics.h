// Integral diagnostics of the vorton field (per unit density unless stated), written to stats.jsonl.
#pragma once

#include <span>

#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"
#include "sim/vortons.h"

namespace eddy {

struct Diagnostics {
  glm::vec3 totalVorticity{0.0f};  // sum omega V                      (m^3/s)
  glm::vec3 linearImpulse{0.0f};   // 1/2 sum x x omega V              (m^4/s)
  glm::vec3 angularImpulse{0.0f};  // 1/3 sum x x (x x omega) V        (m^5/s)
  double kineticEnergy = 0.0;      // rho0 sum u . ((x - centroid) x omega) V (J), exact for unbounded flow
  double enstrophy = 0.0;          // sum |omega|^2 V                  (m^3/s^2)
  double maxVorticity = 0.0;       // max |omega|                      (1/s)
  glm::vec3 centroid{0.0f};        // sum |omega| V x / sum |omega| V; the mean position when omega = 0
  double mass = 0.0;               // sum densityExcess V              (kg)
};

// Ordered, deterministic reductions over vortons; `velocity` is u at each vorton (for the energy).
// `wallPoint`: a point on the scene's plane wall, when there is one. The energy of the half-space flow is
// then taken about it: the vortons and their images form an unbounded field whose energy is twice the real
// half's, and for the real half sum omega x u V is normal to the wall (the force on it), so the energy about
// any point of the plane is exact, and about the vorticity centroid it is not.
Diagnostics computeDiagnostics(const Vortons& v, std::span<const glm::vec3> velocity, float ambientDensity,
                               const glm::vec3* wallPoint = nullptr);

// Volume where sdf < 0, with each point's cell counted fractionally by a linear ramp over one cell width.
// With `fluidFraction` (same lattice; empty = none) each cell counts only its share outside the solids.
double liquidVolume(const UniformGrid<float>& sdf, const UniformGrid<float>* fluidFraction = nullptr);

}  // namespace eddy
