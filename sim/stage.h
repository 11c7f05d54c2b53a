// The stage pipeline: what one step of the simulation is made of.
//
// A Stage is one timed part of a step (integrate, diffusion, operations, remesh, surface, velocity,
// diagnostics, health). It declares its parameters through ParameterBindings next to its settings struct
// (a static `declare`), reads them at the start of every step (`configure`, so edits take effect on the next
// step), and transforms the shared SimState in `run`. World::step is the list of stages run in order; the
// list is in summary.json ("pipeline"). What each stage reads and writes of SimState is stated in its header;
// a stage touches nothing else, so new physics (bodies, heat, combustion, a liquid phase) plugs in as new
// stages and new per-particle fields without editing the others (docs/architecture.md, "Adding a stage").
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "engine/parameters.h"
#include "engine/profiler.h"
#include "engine/uniform_grid.h"
#include "sim/diagnostics.h"
#include "sim/liquid/flip_stats.h"
#include "sim/surface/liquid_surface.h"
#include "sim/thermo/thermo.h"
#include "sim/vortons.h"

namespace eddy {

// What the heat stage measured in the step (J, kg) and since step 0, and the thermal fields' totals after it.
struct ThermoStepStats {
  double heatReleased = 0.0, fuelBurned = 0.0, heatLost = 0.0;  // this step
  double totalHeatReleased = 0.0, totalFuelBurned = 0.0;        // since step 0
  std::size_t burning = 0;                                      // vortons that reacted this step
  double maxExpansionSpeed = 0.0;                               // m/s, the largest expansion push
  double bodyHeat = 0.0;  // J given to the fluid this step by the heated bodies and plane
  ThermoTotals totals;
};

struct StepStats {
  std::int64_t step = 0;
  double time = 0.0;  // s
  double dt = 0.0;    // s, the step just taken (after the CFL cap)
  Diagnostics diagnostics;
  double liquidVolume = 0.0;  // m^3
  double gridMass = 0.0;      // kg, sum of the density grid times cell volume
  SurfaceStats surface;
  GridShape gridShape;
  // ||div omega|| / (||omega|| / h) on the remesh lattice before and after the last projection.
  double divergenceBefore = 0.0, divergenceAfter = 0.0;
  double buoyancyWork = 0.0;  // J, work done by buoyancy on the fluid since step 0 (trapezoidal in time)
  ThermoStepStats thermo;
  FlipStats liquid;  // the liquid's step (liquid.model = flip)
};

// Everything the stages share. Each stage's header says which members it reads and writes.
struct SimState {
  Vortons vortons;
  Tracers tracers;
  std::vector<glm::vec3> velocity;  // u at the vortons' positions (m/s), kept current by the velocity stage
  std::vector<glm::mat3> gradient;  // grad u there (1/s), column b = du/dx_b
  UniformGrid<float> density;       // splatted density excess (kg/m^3)
  // Per vorton: density excess with the equation of state and soot (kg/m^3); empty when no vorton carries
  // heat or soot, and then the density excess is the buoyant one.
  std::vector<float> buoyantExcess;
  // Splatted with the density, on its lattice, when some vorton carries heat or soot (else empty):
  UniformGrid<float> buoyancy;     // buoyantExcess (kg/m^3): the baroclinic term's density
  UniformGrid<float> temperature;  // K above ambient
  UniformGrid<float> smoke;        // kg/m^3
  UniformGrid<float> flame;        // W/m^3
  UniformGrid<float> sdf;          // signed distance to the liquid surface (m)
  // A liquid beside solids: the share of each density point's cell that lies outside them (else empty).
  UniformGrid<float> fluidFraction;
  UniformGrid<glm::vec3> velocityGrid;    // the tracers' velocity grid (tracers.velocity = grid), else empty
  std::vector<float> vorticityMagnitude;  // |omega| per vorton, for the renderer's overlay
  StepStats stats;
  double strainStep = 0.0;  // dt * max|grad u| of the step in flight, grad u at its start
};

// What one step's stages pass along besides the state.
struct StepContext {
  Profiler& profiler;
  double dt = 0.0;  // s: the step's time step, set by the integrate stage (CFL-capped)
};

class Stage {
 public:
  virtual ~Stage() = default;
  // The name in summary.json's pipeline; the profiler rows a stage times are named in its header.
  virtual const char* name() const = 0;
  // Reads this stage's parameters (every step, before any stage runs).
  virtual void configure(const ParameterSet& p) = 0;
  virtual void run(SimState& state, StepContext& context) = 0;
};

// Throws NonFiniteError naming `stage` and `step` when a value is NaN or infinite.
void checkFinite(std::span<const glm::vec3> values, const char* stage, std::int64_t step);
void checkFinite(std::span<const double> values, const char* stage, std::int64_t step);

}  // namespace eddy
