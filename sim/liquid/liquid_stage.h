// The liquid stage: a free-surface liquid (sim/liquid/flip_solver.h) in place of the vortex dynamics, chosen
// by liquid.model = flip. The vortons are the liquid's particles: each carries the liquid's density excess
// (which the surface stage splats, identifies and turns into the SDF, as for any dense fluid), a volume, and
// the vorticity of the liquid's flow at its position; their velocities are the liquid's own (FLIP keeps
// them between steps), held in SimState::velocity, and with liquid.transfer = apic each particle's velocity
// gradient in SimState::gradient (state too). The stage sets the step: dt = min(time.dt, the CFL bound, the
// capillary bound, and with moving bodies time.cfl * h over their fastest surface speed), moves the
// kinematic bodies over it, resamples the solids at their new pose, and advances the clock.
// Parameters: liquid.*, and time.dt, time.cfl, fluid.gravity, fluid.ambient_density.
// Reads: vortons, velocity, gradient, sdf (the last step's surface), stats.liquidVolume. Writes: vortons
// (position, vorticity), velocity, gradient, stats (step, time, dt, liquid); context.dt.
// Profiler rows: transfer, pressure, advect, relax, viscosity (sim/liquid/flip_solver.h); bodies when a
// body moves.
#pragma once

#include <functional>
#include <string>

#include "engine/parameter_bindings.h"
#include "sim/bodies/body_system.h"
#include "sim/liquid/flip_solver.h"
#include "sim/stage.h"

namespace eddy {

struct LiquidSettings {
  bool enabled = false;  // liquid.model = flip
  float density = 1000.0f;
  float surfaceTension = 0.0f;
  float flipRatio = 0.97f;
  float spacing = 0.05f;
  glm::vec3 domainMin{-1.0f}, domainMax{1.0f};
  double tolerance = 1e-6;
  int maxIterations = 500;
  float volumeRate = 0.0f;
  int curvatureSmoothing = 2;
  float densityRelaxation = 1.0f;
  bool affine = false;  // liquid.transfer = apic
  float viscosity = 0.0f;
  bool noSlip = false;  // liquid.walls = no_slip
};

class LiquidStage final : public Stage {
 public:
  static const ParameterBindings<LiquidSettings>& bindings();
  // Throws InputError naming `file` and the field when the domain is empty or too large, or when the air's
  // density is not small next to the liquid's (the void model needs fluid.ambient_density / liquid.density
  // <= 0.01).
  static void validate(const ParameterSet& p, const std::string& file);
  // The box the settings describe, its faces snapped to whole cells.
  static LiquidDomain domainOf(const LiquidSettings& s);

  const char* name() const override { return "liquid"; }
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;

  // The solids' signed distance (positive in the liquid's space) and their velocity, and the domain; call
  // after configure. `bodies` (may be null) are the scene's bodies: when one is kinematic, the stage moves
  // them each step and resamples the solids.
  void setSolids(const LiquidDomain& domain, std::function<float(const glm::vec3&)> solid,
                 FlipSolver::SolidVelocity velocity = {}, BodySystem* bodies = nullptr);
  // Resamples the solids where the bodies are now (a body was placed between steps: the demo's drag).
  void moveSolids();
  const FlipSolver& solver() const { return solver_; }

 private:
  LiquidSettings settings_;
  FlipSettings flip_;
  double maxDt_ = 0.01, cfl_ = 0.5;
  FlipSolver solver_;
  LiquidDomain domain_;
  std::function<float(const glm::vec3&)> solid_;
  FlipSolver::SolidVelocity solidVelocity_;
  BodySystem* scene_ = nullptr;   // the scene's bodies (may be null)
  BodySystem* bodies_ = nullptr;  // the same, non-null only when some body moves
  bool kinematic_ = false, dynamic_ = false;
  std::vector<BodyLoad> loads_;
  void moveDynamicBodies(double dt, SimState& state);
  BodyMotionSettings motion_;
};

}  // namespace eddy
