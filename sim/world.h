// World: the vortons, the per-frame grids and the stages of one step, run in order and timed.
//
// One step, an explicit Runge-Kutta method chosen by time.integrator (rk2 midpoint or Kutta's rk3), "first
// same as last": the velocity at the end of a step is the next step's first stage, so a step costs one
// velocity evaluation per stage after the first:
//   velocity (u, grad u at x_n, cached) -> vorticity rate -> [stage state -> velocity -> vorticity rate]...
//   -> advect vortons (and tracers) -> viscous diffusion (PSE, explicit sub-steps) -> particle operations
//   -> periodic remeshing (M4', then the solenoidal projection and the moment-restoring drop) -> splat
//   density at x_{n+1} -> identify + eikonal (SDF) -> velocity at x_{n+1} -> diagnostics -> health checks.
// The baroclinic term at every stage samples the density grid splatted at x_n. Tracers move with the
// solver's velocity evaluated at them at every stage (tracers.velocity = direct), or with a velocity grid the
// solver fills once per step at x_n (tracers.velocity = grid: the article's hybrid, far cheaper for many
// tracers; with poisson its points inside the vortons' lattice read that lattice's solution at x_n, the
// others come from a second poisson solve no finer than the tracer grid, so the tracers' spread does not
// inflate the vortons' lattice).
// Every stage is recorded in the Profiler; a non-finite value stops the step with NonFiniteError naming the
// stage and step. Parameters are read at the start of every step, so edits take effect on the next one.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <nlohmann/json.hpp>

#include "engine/frame_view.h"
#include "engine/parameters.h"
#include "engine/profiler.h"
#include "engine/scene.h"
#include "engine/uniform_grid.h"
#include "sim/density_splat.h"
#include "sim/diagnostics.h"
#include "sim/health.h"
#include "sim/dynamics/remesh.h"
#include "sim/dynamics/vorticity_projection.h"
#include "sim/neighbors/cell_list.h"
#include "sim/particle_ops.h"
#include "sim/surface/liquid_surface.h"
#include "sim/velocity/velocity_solver.h"
#include "sim/vortons.h"

namespace eddy {

class PoissonSolver;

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
};

class World {
 public:
  World();
  ~World();

  // Declares every simulation parameter (name, range, unit, description) into `p`.
  static void declareParameters(ParameterSet& p);

  ParameterSet& parameters() { return params_; }
  const ParameterSet& parameters() const { return params_; }

  // Applies the scene's parameters and emitters (throws InputError naming the file and field), then builds
  // the step-0 state: density grid, SDF, velocity and diagnostics. `overrides` are "key=value" assignments
  // (the CLI's --set) applied after the scene's own parameters. `seed` drives any randomized emitter.
  void load(const SceneFile& scene, std::uint64_t seed = 1, std::span<const std::string> overrides = {});
  // The most vortons and tracers the scene's emitters and operations may create (sim/budgets.h); takes
  // effect at the next load or reset.
  void setBudget(const ParticleBudget& budget) { budget_ = budget; }
  const ParticleBudget& budget() const { return budget_; }
  // Replaces the vortons (tests, embedding) and rebuilds the step-0 state.
  void setVortons(Vortons v);
  void reset();  // back to the vortons as loaded

  void step();

  const Vortons& vortons() const { return vortons_; }
  const Tracers& tracers() const { return tracers_; }
  void setTracers(Tracers t) { tracers_ = std::move(t); }
  std::span<const glm::vec3> velocity() const { return velocity_; }
  const UniformGrid<float>& density() const { return density_; }
  const UniformGrid<float>& sdf() const { return sdf_; }
  const StepStats& stats() const { return stats_; }
  nlohmann::json statsJson() const;  // one stats.jsonl line
  Profiler& profiler() { return profiler_; }
  FrameView frameView() const;

 private:
  struct Settings;
  Settings readSettings() const;
  void rebuildState();
  void configureSolver(const Settings& s);
  void computeVelocity(const Settings& s, const Vortons& at);
  void tracerVelocityGrid(const Settings& s);
  void diffuse(const Settings& s, double dt);
  void remesh(const Settings& s);
  void updateSurface(const Settings& s);
  void updateDiagnostics(const Settings& s);
  double buoyancyPower(const Settings& s) const;
  void checkFinite(std::span<const glm::vec3> values, const char* stage) const;

  ParameterSet params_;
  Profiler profiler_;
  Vortons initial_, vortons_, midpoint_;
  Tracers initialTracers_, tracers_;
  ParticleOps ops_;
  ParticleBudget budget_;
  nlohmann::json opsJson_;
  std::string opsFile_;
  bool opsInjectEnergy_ = false;
  double initialEnergy_ = 0.0, peakEnergy_ = 0.0, buoyancyPower_ = 0.0;
  std::uint64_t seed_ = 1;
  std::vector<glm::vec3> velocity_, velocityMid_;
  std::vector<glm::mat3> gradient_, gradientMid_;
  std::vector<std::vector<glm::vec3>> ku_, kr_,
      kt_;  // per RK stage: vorton velocity, vorticity rate, tracer velocity
  std::vector<glm::vec3> tracerStage_, tracerVelocity_;
  UniformGrid<glm::vec3> velocityGrid_;
  CellList cells_;
  Remesher remesher_;
  VorticityProjector projector_;
  Vortons remeshed_;
  std::vector<glm::vec3> pseOmega_;
  std::vector<float> pseDensity_;
  std::vector<glm::vec3> gridPoints_;
  std::vector<float> omegaMagnitude_;
  std::unique_ptr<VelocitySolver> solver_;
  std::unique_ptr<PoissonSolver> tracerSolver_;  // poisson only: the tracer grid points off the main lattice
  bool latticeAtVortons_ = false;  // solver_'s last solve was at vortons_ (its lattice is x_n's velocity)
  std::vector<std::uint8_t> covered_;
  std::vector<glm::vec3> farPoints_, farVelocity_;
  std::string solverName_;
  DensitySplatter splatter_;
  UniformGrid<float> density_, sdf_;
  LiquidSurface surface_;
  StepStats stats_;
};

}  // namespace eddy
