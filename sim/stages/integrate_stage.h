// The integrate stage: one explicit Runge-Kutta step (time.integrator: rk2 midpoint or Kutta's rk3) of the
// vortons' positions and vorticity, and of the tracers, under the CFL cap.
//
// "First same as last": stage 0 is the velocity the velocity stage left in the state (u, grad u at x_n), so
// a step costs one velocity evaluation per Runge-Kutta stage after the first. dt = min(time.dt,
// cfl * min(core radius) / max|u|, cfl / max|grad u|) (the spacing CFL and the Lagrangian stability bound).
// The baroclinic term at every stage samples the density grid splatted at x_n (the buoyancy grid, with heat
// and soot, when there is one). Tracers move with the
// solver's velocity at them at every stage (tracers.velocity = direct), or through a velocity grid the
// solver fills once at x_n (grid: the article's hybrid, far cheaper for many tracers).
// Reads: vortons, tracers, velocity, gradient, density, buoyancy. Writes: vortons (position, vorticity),
// tracers (position), velocityGrid, strainStep, stats (step, time, dt: the clock advances here); context.dt.
// Profiler rows: velocity, vorticity, advect, tracers.
#pragma once

#include <vector>

#include "engine/parameter_bindings.h"
#include "sim/particle_ops.h"
#include "sim/stage.h"
#include "sim/stages/velocity_field.h"
#include "sim/stages/vorticity_source.h"

namespace eddy {

struct IntegratorSettings {
  double dt = 0.01;  // s
  int stages = 2;    // 2: midpoint, 3: Kutta
  double cfl = 0.5;
  bool tracersDirect = false;
  float tracerSpacing = 0.0f;  // m; 0 = twice grid.spacing
};

class IntegrateStage final : public Stage {
 public:
  IntegrateStage(VelocityField& velocity, const ParticleOps& operations)
      : velocity_(velocity), operations_(operations) {}
  static const ParameterBindings<IntegratorSettings>& bindings();
  const char* name() const override { return "integrate"; }
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;
  VorticitySource& vorticity() { return vorticity_; }

 private:
  VelocityField& velocity_;
  const ParticleOps& operations_;
  VorticitySource vorticity_;
  IntegratorSettings settings_;
  std::size_t maxGridPoints_ = 0;
  Vortons stage_;  // a Runge-Kutta stage's sources: the vortons with moved positions and vorticity
  std::vector<glm::vec3> stageVelocity_;
  std::vector<glm::mat3> stageGradient_;
  std::vector<std::vector<glm::vec3>> ku_, kr_, kt_;  // per stage: vorton velocity, vorticity rate, tracer u
  std::vector<glm::vec3> tracerStage_;
};

}  // namespace eddy
