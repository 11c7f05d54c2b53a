// World: the simulation state and the pipeline of stages that makes one step (sim/stage.h), run in order
// and timed:
//   integrate (Runge-Kutta step of vortons and tracers, CFL-capped; first same as last) -> diffusion (PSE)
//   -> heat (cooling, combustion, thermal expansion) -> operations (emitters, kills, the domain's sponge)
//   -> remesh (every remesh.period steps: M4', the solenoidal projection, the moment-restoring drop)
//   -> walls (particles back on the fluid side of the scene's wall; its images act in every velocity
//   evaluation) -> buoyancy (each vorton's buoyant density from its heat and soot) -> surface (splat density
//   and the volume fields at x_{n+1}, identify, fill the SDF) -> velocity (u, grad u at x_{n+1}) ->
//   diagnostics
//   -> health (energy budget, stability checks).
// Each stage declares its own parameters (World::declareParameters collects them) and reads them at the
// start of every step, so edits take effect on the next one. A non-finite value stops the step with
// NonFiniteError naming the stage and step; the health stage stops a run going bad with UnstableError.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/archive.h"
#include "engine/frame_view.h"
#include "engine/parameters.h"
#include "engine/profiler.h"
#include "engine/scene.h"
#include "engine/uniform_grid.h"
#include "sim/budgets.h"
#include "sim/particle_ops.h"
#include "sim/stage.h"
#include "sim/stages/velocity_field.h"
#include "sim/vortons.h"

namespace eddy {

class SurfaceStage;
class DiagnosticsStage;
class HealthStage;
class BuoyancyStage;
class WallsStage;
class DiffusionStage;
class RemeshStage;
class LiquidStage;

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
  // Replaces the vortons (tests, embedding) and rebuilds the step-0 state. For a liquid (liquid.model =
  // flip), `velocity` is the particles' (zero where missing); otherwise it is not used.
  void setVortons(Vortons v, std::vector<glm::vec3> velocity = {});
  void reset();  // back to the vortons as loaded

  void step();

  const Vortons& vortons() const { return state_.vortons; }
  bool isLiquid() const { return liquidMode_; }  // the scene chose liquid.model = flip
  const Tracers& tracers() const { return state_.tracers; }
  void setTracers(Tracers t) { state_.tracers = std::move(t); }
  std::span<const glm::vec3> velocity() const { return state_.velocity; }
  const UniformGrid<float>& density() const { return state_.density; }
  const UniformGrid<float>& sdf() const { return state_.sdf; }
  const StepStats& stats() const { return state_.stats; }
  const BodySystem& bodies() const { return bodies_; }  // the solid bodies other than the plane
  // Moves body i (0 <= i < bodies().bodies().size()) to `position` with `velocity` (the demo's drag: the
  // velocity is what the fluid sees of the motion). Call between steps.
  void placeBody(std::size_t i, const glm::vec3& position, const glm::vec3& velocity);
  nlohmann::json statsJson() const;  // one stats.jsonl line
  Profiler& profiler() { return profiler_; }
  FrameView frameView() const;
  // The stages of a step, in order (summary.json's "pipeline").
  // Checkpoints: everything a later step depends on (parameter values, vortons, tracers, the step and
  // time, the operations' random streams and carries, the health budget's running state). What is
  // derived from those (density grid, SDF, velocity, diagnostics) is rebuilt on reading, by the same code
  // that made it, so a restored World steps on bitwise as the one that was written. readState expects a
  // World loaded from the same scene, seed and overrides; it throws InputError naming the archive's file
  // when the archive does not match.
  void writeState(ArchiveWriter& out) const;
  void readState(ArchiveReader& in);
  std::vector<std::string> pipeline() const;

 private:
  void configure();  // every stage reads its parameters
  void rebuildState();
  void rebuildDerived();  // density, SDF, velocity, diagnostics from the particles
  void loadBodies(SceneBodies scene, const Vortons& v, const std::string& file);

  ParameterSet params_;
  Profiler profiler_;
  SimState state_;
  Vortons initial_;
  Tracers initialTracers_;
  ParticleOps ops_;
  ParticleBudget budget_;
  nlohmann::json opsJson_;
  std::string opsFile_;
  std::uint64_t seed_ = 1;
  VelocityField velocityField_;
  BodySystem bodies_;                           // the scene's solid bodies (the plane is kept by the stages)
  std::vector<Body> initialBodies_;             // their state at load, for reset
  std::vector<BodyView> bodyViews_;             // what frameView shows of them, refreshed after each step
  std::vector<std::unique_ptr<Stage>> stages_;  // every stage, whichever pipeline runs it
  std::vector<Stage*> gasPipeline_, liquidPipeline_;
  std::vector<Stage*> pipeline_;  // the one the scene chose (liquid.model)
  bool liquidMode_ = false;
  std::vector<glm::vec3> initialVelocity_;  // the liquid particles' at load
  // The stages World also runs outside the pipeline (rebuilding the step-0 state) or asks for settings.
  SurfaceStage* surface_ = nullptr;
  VelocityStage* velocityStage_ = nullptr;
  DiagnosticsStage* diagnostics_ = nullptr;
  HealthStage* health_ = nullptr;
  BuoyancyStage* buoyancy_ = nullptr;
  WallsStage* walls_ = nullptr;
  DiffusionStage* diffusion_ = nullptr;
  RemeshStage* remesh_ = nullptr;
  LiquidStage* liquid_ = nullptr;
};

}  // namespace eddy
