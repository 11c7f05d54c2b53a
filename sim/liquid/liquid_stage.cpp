#include "sim/liquid/liquid_stage.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "sim/stages/integrate_stage.h"
#include "sim/stages/vorticity_source.h"

namespace eddy {
namespace {
const Choices<bool>& transfers() {
  static const Choices<bool> table("liquid.transfer", {{"flip", false}, {"apic", true}});
  return table;
}
const Choices<bool>& models() {
  static const Choices<bool> table("liquid.model", {{"none", false}, {"flip", true}});
  return table;
}
const Choices<bool>& wallConditions() {
  static const Choices<bool> table("liquid.walls", {{"slip", false}, {"no_slip", true}});
  return table;
}
// Cells a liquid domain may have (each costs about 120 bytes of solver state).
constexpr double kMaxLiquidCells = 64.0 * 1024 * 1024;
}  // namespace

const ParameterBindings<LiquidSettings>& LiquidStage::bindings() {
  using S = LiquidSettings;
  static const auto b =
      ParameterBindings<S>()
          .choice("liquid.model", &S::enabled, models(),
                  "none: the vortons are a gas (vortex dynamics); flip: they are a free-surface liquid, "
                  "moved by a pressure projection on a staggered grid (docs/liquid.md). Chosen at load.")
          .real("liquid.density", &S::density, 1.0, 1e5, "kg/m^3",
                "The liquid's density; the air (fluid.ambient_density) must be at most 1/100 of it.")
          .real("liquid.surface_tension", &S::surfaceTension, 0.0, 10.0, "N/m",
                "Surface tension sigma: a pressure jump sigma * kappa across the surface, the curvature "
                "kappa taken from the signed distance field (water-air: 0.072).")
          .choice("liquid.transfer", &S::affine, transfers(),
                  "Particle <-> grid transfer: apic = affine particle-in-cell (each particle carries its "
                  "velocity gradient: keeps rotation and shear without FLIP's grid-scale noise); flip = the "
                  "FLIP/PIC blend of liquid.flip_ratio.")
          .real("liquid.flip_ratio", &S::flipRatio, 0.0, 1.0, "",
                "With liquid.transfer = flip, the blend of the particles' velocity update: 1 = FLIP (keeps "
                "vortices and splashes, noisier), 0 = PIC (smooth, damps the flow).")
          .real("liquid.spacing", &S::spacing, 1e-4, 10.0, "m",
                "Cell size of the liquid's pressure grid; its particles sit at half this spacing.")
          .vec3("liquid.domain_min", &S::domainMin, -1e4, 1e4, "m",
                "Lower corner of the liquid's box (its faces are solid, free-slip walls).")
          .vec3("liquid.domain_max", &S::domainMax, -1e4, 1e4, "m", "Upper corner of the liquid's box.")
          .real("liquid.tolerance", &S::tolerance, 1e-12, 1e-2, "",
                "Pressure solve: stop when the residual is this fraction of the right-hand side.")
          .integer("liquid.max_iterations", &S::maxIterations, 1, 100000, "",
                   "Pressure solve: the most conjugate-gradient iterations.")
          .real("liquid.volume_rate", &S::volumeRate, 0.0, 100.0, "1/s",
                "Volume control: a divergence of this rate times the relative volume error drives the "
                "liquid's volume (inside its surface) back to its particles' volume; 0 = off.")
          .integer("liquid.curvature_smoothing", &S::curvatureSmoothing, 0, 8, "passes",
                   "Binomial filter passes over the SDF before its curvature is taken: each damps the "
                   "particles' grid-scale bumps fourfold and moves a sphere's surface by h^2 / (2 R).")
          .real("liquid.density_relaxation", &S::densityRelaxation, 0.0, 1.0, "",
                "Fraction of the particles' bunching undone each step by moving them apart (keeps the "
                "liquid's volume; 0 = off).")
          .real("liquid.viscosity", &S::viscosity, 0.0, 1.0, "m^2/s",
                "Kinematic viscosity of the liquid, solved implicitly (stable at any value) with a "
                "stress-free surface (walls: liquid.walls): water 1e-6, olive oil 1e-4, honey about 1e-2; "
                "0 = inviscid.")
          .choice("liquid.walls", &S::noSlip, wallConditions(),
                  "With liquid.viscosity > 0, the tangential condition on the box's walls: slip (free slip: "
                  "they hold no stress) or no_slip (the liquid sticks: a viscous liquid creeps along them). "
                  "Bodies' walls are free-slip.");
  return b;
}

LiquidDomain LiquidStage::domainOf(const LiquidSettings& s) {
  LiquidDomain d;
  d.min = s.domainMin;
  d.h = s.spacing;
  const glm::vec3 extent = (s.domainMax - s.domainMin) / s.spacing;
  d.nx = std::max(1, int(std::lround(extent.x)));
  d.ny = std::max(1, int(std::lround(extent.y)));
  d.nz = std::max(1, int(std::lround(extent.z)));
  return d;
}

void LiquidStage::validate(const ParameterSet& p, const std::string& file) {
  const LiquidSettings s = bindings().read(p);
  if (!s.enabled) return;
  const glm::vec3 extent = (s.domainMax - s.domainMin) / s.spacing;
  if (!(extent.x >= 2.0f && extent.y >= 2.0f && extent.z >= 1.0f))
    throw InputError(
        describe(file, "parameters.liquid.domain_max",
                 "must exceed liquid.domain_min by at least two cells of liquid.spacing in x and "
                 "y and one in z"),
        {"liquid.domain_min", "liquid.domain_max", "liquid.spacing"});
  const double cells = double(extent.x) * double(extent.y) * double(extent.z);
  if (cells > kMaxLiquidCells)
    throw InputError(describe(file, "parameters.liquid.spacing",
                              "makes " + std::to_string(std::llround(cells)) + " liquid cells (at most " +
                                  std::to_string(std::llround(kMaxLiquidCells)) + "); increase it"),
                     {"liquid.spacing"});
  const VorticitySettings air = VorticitySource::bindings().read(p);
  if (!(double(air.ambientDensity) <= 0.01 * double(s.density)))
    throw InputError(describe(file, "parameters.fluid.ambient_density",
                              "must be at most 1/100 of liquid.density (" + std::to_string(s.density) +
                                  " kg/m^3) for a free-surface liquid: the air is modelled as a void"),
                     {"fluid.ambient_density", "liquid.density"});
}

void LiquidStage::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  const IntegratorSettings time = IntegrateStage::bindings().read(p);
  maxDt_ = time.dt;
  cfl_ = time.cfl > 0.0 ? time.cfl : 1.0;
  flip_.density = settings_.density;
  flip_.surfaceTension = settings_.surfaceTension;
  flip_.flipRatio = settings_.flipRatio;
  flip_.gravity = VorticitySource::bindings().read(p).gravity;
  flip_.tolerance = settings_.tolerance;
  flip_.maxIterations = settings_.maxIterations;
  flip_.volumeRate = settings_.volumeRate;
  flip_.curvatureSmoothing = settings_.curvatureSmoothing;
  flip_.densityRelaxation = settings_.densityRelaxation;
  flip_.affine = settings_.affine;
  flip_.viscosity = settings_.viscosity;
  flip_.noSlip = settings_.noSlip;
  const VorticitySettings fluid = VorticitySource::bindings().read(p);
  motion_.gravity = fluid.gravity;
  motion_.ambientDensity = fluid.ambientDensity;
}

void LiquidStage::setSolids(const LiquidDomain& domain, std::function<float(const glm::vec3&)> solid,
                            FlipSolver::SolidVelocity velocity, BodySystem* bodies) {
  domain_ = domain;
  solid_ = std::move(solid);
  scene_ = bodies;
  auto any = [&](BodyMotion m) {
    return bodies && std::any_of(bodies->bodies().begin(), bodies->bodies().end(),
                                 [m](const Body& b) { return b.motion == m; });
  };
  kinematic_ = any(BodyMotion::Kinematic);
  dynamic_ = any(BodyMotion::Dynamic);
  bodies_ = kinematic_ || dynamic_ ? bodies : nullptr;
  solidVelocity_ = std::move(velocity);
  // The pressure's load is taken on each dynamic body, from the cells whose nearest solid within 2h it is.
  if (dynamic_) {
    const float reach = 2.0f * domain_.h;
    solver_.setLoadOwner(
        [bodies, reach](const glm::vec3& x) {
          int best = -1;
          float nearest = reach;
          for (std::size_t i = 0; i < bodies->bodies().size(); ++i) {
            const float d = bodies->bodies()[i].distance(x);
            if (d < nearest) {
              nearest = d;
              best = int(i);
            }
          }
          return best >= 0 && bodies->bodies()[std::size_t(best)].motion == BodyMotion::Dynamic ? best : -1;
        },
        int(bodies->bodies().size()));
  } else {
    solver_.setLoadOwner({}, 0);
  }
  moveSolids();
}

void LiquidStage::moveSolids() {
  // The solids' velocity is only sampled where some body moves: at rest the walls need none.
  const bool moving =
      scene_ && std::any_of(scene_->bodies().begin(), scene_->bodies().end(), [](const Body& b) {
        return b.motion != BodyMotion::Static || glm::length(b.velocity) > 0.0f ||
               glm::length(b.angularVelocity) > 0.0f;
      });
  solver_.setDomain(domain_, solid_, moving ? solidVelocity_ : FlipSolver::SolidVelocity{});
}

// The dynamic bodies after the step's projection: gravity and the liquid's pressure on them (the pressure
// holds the buoyancy, so a body floats where its weight equals the displaced liquid's), explicit, with half
// the displaced liquid's mass of extra inertia (a fully submerged sphere's added mass, at least a floating
// body's) so that the one-step lag of the pressure's added-mass reaction stays stable for light bodies.
// Then the box's walls: a body is kept inside by the point of the wall below its centroid (exact for a
// sphere), losing its velocity into the wall.
void LiquidStage::moveDynamicBodies(double dt, SimState& state) {
  const std::vector<FlipSolver::SolidLoad>& loads = solver_.loads();
  std::vector<Body>& bodies = bodies_->bodies();
  const std::vector<glm::vec3> centroids = bodies_->flowPoints();
  loads_.assign(bodies.size(), BodyLoad{});
  for (std::size_t i = 0, k = 0; i < bodies.size(); ++i) {
    if (bodies[i].motion != BodyMotion::Dynamic) continue;
    const glm::dvec3 c(centroids[k++]);
    loads_[i].force = glm::vec3(loads[i].force);
    loads_[i].torque = glm::vec3(loads[i].moment - glm::cross(c, loads[i].force));
    loads_[i].extraMass = float(0.5 * double(settings_.density) * bodies[i].geometry.volume());
  }
  BodyMotionSettings dynamic = motion_;
  dynamic.moveKinematic = false;
  dynamic.loads = &loads_;
  bodies_->advance(dt, dynamic, state.density, state.stats.time + dt);
  const glm::vec3 lo = domain_.min, hi = domain_.max();
  const float gap = 0.25f * domain_.h;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    Body& b = bodies[i];
    if (b.motion != BodyMotion::Dynamic) continue;
    glm::vec3 position = b.position, velocity = b.velocity;
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        glm::vec3 wall = position;
        wall[a] = side == 0 ? lo[a] : hi[a];
        const float depth = gap - b.distance(wall);  // how far the body reaches past the gap to the wall
        if (depth <= 0.0f) continue;
        position[a] += side == 0 ? depth : -depth;
        if (side == 0 ? velocity[a] < 0.0f : velocity[a] > 0.0f) velocity[a] = 0.0f;
      }
    if (position != b.position || velocity != b.velocity)
      bodies_->place(i, position, b.orientation, velocity);
  }
  moveSolids();
  // The bodies moved after this step's advection: the particles they now cover go out at once.
  solver_.keepOutOfSolids(state.vortons.position, state.velocity);
}

void LiquidStage::run(SimState& state, StepContext& context) {
  Vortons& v = state.vortons;
  state.velocity.resize(v.size(), glm::vec3(0.0f));
  double dt = std::min(maxDt_, solver_.stableStep(state.velocity, cfl_, flip_));
  if (bodies_) {
    // A moving wall advances at most time.cfl cells a step, so it cannot pass particles.
    const double speed = bodies_->maxSurfaceSpeed();
    if (speed > 0.0) dt = std::min(dt, cfl_ * double(domain_.h) / speed);
    if (kinematic_) {
      auto scope = context.profiler.scope("bodies");
      BodyMotionSettings kinematic = motion_;
      kinematic.moveDynamic = false;
      bodies_->advance(dt, kinematic, state.density, state.stats.time + dt);
      moveSolids();
    }
  }
  context.dt = dt;
  const double target = std::accumulate(v.volume.begin(), v.volume.end(), 0.0);
  // APIC's per-particle C lives in state.gradient (the particles' velocity gradient); FLIP keeps none.
  if (flip_.affine)
    state.gradient.resize(v.size(), glm::mat3(0.0f));
  else
    state.gradient.clear();
  state.stats.liquid =
      solver_.step(v.position, state.velocity, state.gradient, v.volume, v.vorticity, state.sdf, target,
                   state.stats.liquidVolume, float(dt), flip_, context.profiler);
  if (dynamic_) {
    auto scope = context.profiler.scope("bodies");
    moveDynamicBodies(dt, state);
  }
  checkFinite(v.position, "liquid", state.stats.step + 1);
  checkFinite(state.velocity, "liquid", state.stats.step + 1);
  state.stats.step += 1;
  state.stats.time += dt;
  state.stats.dt = dt;
}

}  // namespace eddy
