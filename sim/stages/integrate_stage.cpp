#include "sim/stages/integrate_stage.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "engine/parallel.h"
#include "sim/stages/surface_stage.h"
#include "sim/tracer_advection.h"

namespace eddy {

namespace {

// Butcher tableaux: a[i][j] for stage i from stage j, b[j] the weights.
struct Tableau {
  int stages;
  double a[3][3];
  double b[3];
};
constexpr Tableau kMidpoint{2, {{0, 0, 0}, {0.5, 0, 0}, {0, 0, 0}}, {0.0, 1.0, 0.0}};
constexpr Tableau kKutta3{3, {{0, 0, 0}, {0.5, 0, 0}, {-1.0, 2.0, 0}}, {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0}};

const Choices<int>& schemes() {
  static const Choices<int> table("time.integrator", {{"rk2", 2}, {"rk3", 3}});
  return table;
}
const Choices<bool>& tracerModes() {
  static const Choices<bool> table("tracers.velocity", {{"grid", false}, {"direct", true}});
  return table;
}

// dt * sum_j weight[j] k[j][i], the increment of one Runge-Kutta combination.
inline glm::vec3 increment(const std::vector<std::vector<glm::vec3>>& k, std::size_t i, const double* weight,
                           int count, double dt) {
  glm::vec3 d(0.0f);
  for (int j = 0; j < count; ++j) d += float(dt * weight[j]) * k[j][i];
  return d;
}

}  // namespace

const ParameterBindings<IntegratorSettings>& IntegrateStage::bindings() {
  using S = IntegratorSettings;
  static const auto b =
      ParameterBindings<S>()
          .real("time.dt", &S::dt, 1e-5, 1.0, "s", "Largest time step; the CFL cap may take a smaller one.")
          .choice("time.integrator", &S::stages, schemes(),
                  "Explicit Runge-Kutta scheme: rk2 (midpoint, 2 velocity evaluations) or rk3 (Kutta, 3).")
          .real("time.cfl", &S::cfl, 0.0, 5.0, "",
                "Courant number: dt <= cfl * min(core radius) / max(|u|, body surface speed) and dt <= cfl / "
                "max|grad u| (the "
                "Lagrangian stability bound); 0 turns the cap off (only to demonstrate an unstable run).")
          .choice("tracers.velocity", &S::tracersDirect, tracerModes(),
                  "How tracers get velocity: grid (the solver fills a velocity grid once per step, sampled "
                  "trilinearly) or direct (the solver at every tracer at every stage).")
          .real("tracers.grid_spacing", &S::tracerSpacing, 0.0, 10.0, "m",
                "Cell size of the tracers' velocity grid; 0 = twice grid.spacing.");
  return b;
}

void IntegrateStage::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  const SurfaceStageSettings grid = SurfaceStage::bindings().read(p);
  if (settings_.tracerSpacing <= 0.0f) settings_.tracerSpacing = 2.0f * grid.spacing;
  maxGridPoints_ = std::size_t(grid.maxPoints);
  vorticity_.configure(p);
}

void IntegrateStage::run(SimState& state, StepContext& context) {
  Vortons& v = state.vortons;
  Tracers& tracers = state.tracers;
  const std::int64_t step = state.stats.step + 1;
  const std::size_t n = v.size();
  // The free stream the bodies' no-through condition sees is the vortons' wind.
  velocity_.setFreeStream(operations_.wind(ParticleTarget::Vortons));
  if (!velocity_.current(n, state.velocity.size()))
    velocity_.atVortons(v, true, state.velocity, state.gradient, context.profiler, step, state.stats.time);
  const Tableau& tab = settings_.stages == 3 ? kKutta3 : kMidpoint;

  // CFL cap from the velocity and its gradient at the start of the step.
  double dt = settings_.dt;
  {
    float maxU = 0.0f, maxG = 0.0f, minR = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      maxU = std::max(maxU, glm::length(state.velocity[i]));
      const glm::mat3& g = state.gradient[i];
      maxG = std::max(maxG, std::sqrt(glm::dot(g[0], g[0]) + glm::dot(g[1], g[1]) + glm::dot(g[2], g[2])));
      minR = std::min(minR, v.radius[i]);
    }
    if (settings_.cfl > 0.0 && maxU > 0.0f) dt = std::min(dt, settings_.cfl * double(minR) / double(maxU));
    if (settings_.cfl > 0.0 && maxG > 0.0f) dt = std::min(dt, settings_.cfl / double(maxG));
    // A moving body's surface advances at most cfl core radii per step: it cannot sweep past a vorton
    // that the walls stage would then have to push out across it.
    const float bodySpeed = velocity_.bodies() ? velocity_.bodies()->maxSurfaceSpeed() : 0.0f;
    if (settings_.cfl > 0.0 && bodySpeed > 0.0f && n > 0)
      dt = std::min(dt, settings_.cfl * double(minR) / double(bodySpeed));
    state.strainStep = dt * double(maxG);
  }
  context.dt = dt;

  const glm::vec3 windV = operations_.wind(ParticleTarget::Vortons);
  const glm::vec3 windT = operations_.wind(ParticleTarget::Tracers);
  const std::size_t nt = tracers.size();
  ku_.resize(3);
  kr_.resize(3);
  kt_.resize(3);
  for (int i = 0; i < tab.stages; ++i) {
    ku_[i].resize(n);
    kr_[i].resize(n);
    kt_[i].resize(nt);
  }
  if (nt > 0 && !settings_.tracersDirect) {
    auto scope = context.profiler.scope("tracers");
    velocity_.fillTracerGrid(v, tracers.position, settings_.tracerSpacing, maxGridPoints_, state.velocityGrid,
                             step, context.profiler);
  }
  // Stage velocity of the tracers at `positions`, with `sources` the stage's vortons (direct mode only:
  // grid mode advects the tracers in one pass after the vortons).
  const bool tracersDirect = nt > 0 && settings_.tracersDirect;
  auto tracerStageVelocity = [&](const Vortons& sources, std::span<const glm::vec3> positions,
                                 std::vector<glm::vec3>& out) {
    if (!tracersDirect) return;
    velocity_.atPoints(sources, positions, out, context.profiler);
    for (glm::vec3& u : out) u += windT;
    checkFinite(out, "tracers", step);
  };

  // The baroclinic term's density: the buoyancy grid (with heat and soot) when there is one.
  const UniformGrid<float>& buoyant = state.buoyancy.empty() ? state.density : state.buoyancy;
  // Stage 0 is the cached velocity at x_n.
  vorticity_.evaluate(v.position, v.vorticity, state.gradient, buoyant, kr_[0], context.profiler, step);
  for (std::size_t i = 0; i < n; ++i) ku_[0][i] = state.velocity[i] + windV;
  tracerStageVelocity(v, tracers.position, kt_[0]);

  for (int st = 1; st < tab.stages; ++st) {
    {
      auto scope = context.profiler.scope("advect");
      stage_ = v;
      parallel::forEach(
          0, n,
          [&](std::size_t i) {
            stage_.position[i] += increment(ku_, i, tab.a[st], st, dt);
            stage_.vorticity[i] += increment(kr_, i, tab.a[st], st, dt);
          },
          1024);
      tracerStage_.resize(nt);
      for (std::size_t i = 0; tracersDirect && i < nt; ++i)
        tracerStage_[i] = tracers.position[i] + increment(kt_, i, tab.a[st], st, dt);
    }
    velocity_.atVortons(stage_, false, stageVelocity_, stageGradient_, context.profiler, step);
    vorticity_.evaluate(stage_.position, stage_.vorticity, stageGradient_, buoyant, kr_[st], context.profiler,
                        step);
    for (std::size_t i = 0; i < n; ++i) ku_[st][i] = stageVelocity_[i] + windV;
    tracerStageVelocity(stage_, tracerStage_, kt_[st]);
  }
  {
    auto scope = context.profiler.scope("advect");
    parallel::forEach(
        0, n,
        [&](std::size_t i) {
          v.position[i] += increment(ku_, i, tab.b, tab.stages, dt);
          v.vorticity[i] += increment(kr_, i, tab.b, tab.stages, dt);
        },
        1024);
    for (std::size_t i = 0; tracersDirect && i < nt; ++i)
      tracers.position[i] += increment(kt_, i, tab.b, tab.stages, dt);
    checkFinite(v.position, "advect", step);
    checkFinite(v.vorticity, "advect", step);
  }
  if (nt > 0 && !settings_.tracersDirect) {
    auto scope = context.profiler.scope("tracers");
    advectInField(tracers.position, dt, settings_.stages == 3 ? RkScheme::Kutta3 : RkScheme::Midpoint2,
                  [&](const glm::vec3& x) { return state.velocityGrid.sample(x) + windT; });
  }
  checkFinite(tracers.position, "tracers", step);
  state.stats.step = step;
  state.stats.time += dt;
  state.stats.dt = dt;
}

}  // namespace eddy
