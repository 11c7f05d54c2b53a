// The velocity field of the vortons: the chosen Biot-Savart solver, its parameters (velocity.*), and the
// evaluations the stages ask of it. Shared by the integrate stage (its Runge-Kutta stages and the tracers)
// and the velocity stage (u and grad u at the step's end, the next step's first stage).
// Profiler rows: "velocity" (each solve at vortons), "tracers" (solves at tracer points).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "engine/parameter_bindings.h"
#include "engine/profiler.h"
#include "engine/uniform_grid.h"
#include "sim/bodies/body_system.h"
#include "sim/bodies/walls.h"
#include "sim/stage.h"
#include "sim/velocity/velocity_solver.h"
#include "sim/vortons.h"

namespace eddy {

class PoissonSolver;

struct VelocitySettings {
  std::string solver = "direct";
  CoreKind core = CoreKind::RosenheadMoore;
  float theta = VelocityOptions{}.theta;
  int leafSize = VelocityOptions{}.leafSize;
  float gridSpacing = VelocityOptions{}.gridSpacing;
  double gridFactor = VelocityOptions{}.gridFactor;
  VelocityOptions options() const;
};

class VelocityField {
 public:
  VelocityField();
  ~VelocityField();
  static const ParameterBindings<VelocitySettings>& bindings();

  // Reads velocity.*; a changed velocity.solver replaces the solver (and invalidates the cached state).
  void configure(const ParameterSet& p);
  // A wall (sim/bodies/walls.h): from now on every evaluation adds the sources' mirror images, so the field
  // has no normal velocity on the plane. nullopt: unbounded fluid.
  void setWall(const std::optional<Plane>& wall) {
    if (wall.has_value() != wall_.has_value() ||
        (wall && (wall->point != wall_->point || wall->normal != wall_->normal)))
      stale_ = true;
    wall_ = wall;
  }
  const std::optional<Plane>& wall() const { return wall_; }
  // Solid bodies (sim/bodies/body_system.h): from now on every evaluation fits their no-through sources to
  // the vortons' field (and `freeStream`) and adds their flow. nullptr: none.
  void setBodies(BodySystem* bodies) {
    bodies_ = bodies && !bodies->empty() ? bodies : nullptr;
    stale_ = true;
  }
  void setFreeStream(const glm::vec3& u) { freeStream_ = u; }
  const BodySystem* bodies() const { return bodies_; }
  // Whether the state's cached velocity was computed by the current solver for `count` vortons.
  bool current(std::size_t count, std::size_t cached) const { return solver_ && !stale_ && cached == count; }
  // u and grad u induced by `sources` at their own positions. `isState`: the sources are the state's own
  // vortons (then a poisson lattice holds x_n's field, which the tracer grid reads back, and the same solve
  // samples the flow at the dynamic bodies' centroids for BodySystem::sampleFlow, at time `time`).
  void atVortons(const Vortons& sources, bool isState, std::vector<glm::vec3>& u, std::vector<glm::mat3>& g,
                 Profiler& profiler, std::int64_t step, double time = 0.0);
  // u induced by `sources` at `at` (the tracers, direct mode).
  void atPoints(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> out,
                Profiler& profiler);
  // Fills `grid` (a box over the tracers, spacing h, one cell of margin) with u induced by `vortons` at x_n.
  // Throws InputError when the box needs more than 4096 cells along an axis or more than maxPoints points.
  void fillTracerGrid(const Vortons& vortons, std::span<const glm::vec3> tracers, float h,
                      std::size_t maxPoints, UniformGrid<glm::vec3>& grid, std::int64_t step,
                      Profiler& profiler);

 private:
  VelocitySettings settings_;
  std::unique_ptr<VelocitySolver> solver_;
  std::string solverName_;
  bool stale_ = true;
  bool latticeAtVortons_ = false;  // solver_'s last solve was at the state's vortons (x_n's velocity)
  std::unique_ptr<PoissonSolver> farSolver_;  // poisson only: the tracer grid points off the main lattice
  std::vector<glm::vec3> gridPoints_, farPoints_, farVelocity_;
  std::vector<std::uint8_t> covered_;
  std::optional<Plane> wall_;
  Vortons imaged_;  // the sources with their mirror images, when there is a wall
  BodySystem* bodies_ = nullptr;
  glm::vec3 freeStream_{0.0f};
  bool bodiesAtState_ = false;  // the bodies' sources were last fitted to the state's vortons
  std::vector<glm::vec3> combined_, combinedVelocity_;
  std::vector<glm::mat3> combinedGradient_;
  // The solver's field of `sources` at `at`, with the bodies' sources fitted to it and added. With
  // `flowTime` >= 0 (and a gradient asked for) it also samples the dynamic bodies' flow.
  void evaluate(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> u,
                std::span<glm::mat3> g, Profiler& profiler, double flowTime = -1.0);
  // `sources`, or them and their images when there is a wall.
  const Vortons& withWall(const Vortons& sources);
};

}  // namespace eddy

namespace eddy {

// The velocity stage: u and grad u at the vortons' new positions x_{n+1}, which the diagnostics use and the
// next step's integrate stage takes as its first Runge-Kutta stage. The field is configured by its owner.
// Reads: vortons. Writes: velocity, gradient, the dynamic bodies' flow samples. Profiler row: velocity.
class VelocityStage final : public Stage {
 public:
  explicit VelocityStage(VelocityField& field) : field_(field) {}
  const char* name() const override { return "velocity"; }
  void configure(const ParameterSet&) override {}
  void run(SimState& state, StepContext& context) override {
    field_.atVortons(state.vortons, true, state.velocity, state.gradient, context.profiler, state.stats.step,
                     state.stats.time);
  }

 private:
  VelocityField& field_;
};

}  // namespace eddy
