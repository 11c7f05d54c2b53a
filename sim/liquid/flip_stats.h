// What one step of the liquid (sim/liquid/flip_solver.h) measured: in StepStats and stats.jsonl's "liquid".
#pragma once

#include <cstddef>

namespace eddy {

struct FlipStats {
  int iterations = 0;           // conjugate-gradient iterations of the pressure solve
  double residual = 0.0;        // its final residual relative to the right-hand side
  std::size_t liquidCells = 0;  // cells the pressure was solved in
  float maxSpeed = 0.0f;        // m/s, of the particles after the step
  double kineticEnergy = 0.0;   // J, of the particles after the step
  float maxCurvature = 0.0f;    // 1/m, largest |kappa| at the free surface
  float maxCompression = 0.0f;  // the largest excess of particle volume over a cell's volume (fraction)
  int densityIterations = 0;    // iterations of the density relaxation's solve
  int viscosityIterations = 0;  // conjugate-gradient iterations of the viscous step (0 when inviscid)
};

}  // namespace eddy
