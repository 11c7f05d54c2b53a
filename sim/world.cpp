#include "sim/world.h"

#include <algorithm>

#include "engine/error.h"
#include "sim/emitters.h"
#include "sim/stages/diagnostics_stage.h"
#include "sim/stages/diffusion_stage.h"
#include "sim/stages/health_stage.h"
#include "sim/stages/integrate_stage.h"
#include "sim/stages/operations_stage.h"
#include "sim/stages/remesh_stage.h"
#include "sim/stages/surface_stage.h"
#include "sim/bodies/walls_stage.h"
#include "sim/liquid/liquid_emitters.h"
#include "sim/liquid/liquid_stage.h"
#include "sim/thermo/thermo_stages.h"

namespace eddy {

World::World() {
  declareParameters(params_);
  auto own = [&](auto stage) {
    auto* raw = stage.get();
    stages_.push_back(std::move(stage));
    return raw;
  };
  auto* integrate = own(std::make_unique<IntegrateStage>(velocityField_, ops_));
  diffusion_ = own(std::make_unique<DiffusionStage>());
  auto* heat = own(std::make_unique<HeatStage>());
  auto* operations = own(std::make_unique<OperationsStage>(ops_));
  remesh_ = own(std::make_unique<RemeshStage>());
  walls_ = own(std::make_unique<WallsStage>());
  buoyancy_ = own(std::make_unique<BuoyancyStage>());
  surface_ = own(std::make_unique<SurfaceStage>());
  velocityStage_ = own(std::make_unique<VelocityStage>(velocityField_));
  diagnostics_ = own(std::make_unique<DiagnosticsStage>());
  health_ = own(std::make_unique<HealthStage>());
  liquid_ = own(std::make_unique<LiquidStage>());
  gasPipeline_ = {integrate, diffusion_, heat,           operations,   remesh_, walls_,
                  buoyancy_, surface_,   velocityStage_, diagnostics_, health_};
  // A liquid's step: the liquid's own dynamics, then the same surface, diagnostics and health as a gas's.
  liquidPipeline_ = {liquid_, surface_, diagnostics_, health_};
  pipeline_ = gasPipeline_;
}
World::~World() = default;

// The order of --list-parameters and of the demo's panels: the stages' groups in pipeline order.
void World::declareParameters(ParameterSet& p) {
  IntegrateStage::bindings().declare(p);
  VelocityField::bindings().declare(p);
  VorticitySource::bindings().declare(p);
  DiffusionStage::bindings().declare(p);
  HeatStage::thermoBindings().declare(p);
  HeatStage::combustionBindings().declare(p);
  RemeshStage::bindings().declare(p);
  WallsStage::bindings().declare(p);
  HealthStage::bindings().declare(p);
  SurfaceStage::bindings().declare(p);
  LiquidStage::bindings().declare(p);
}

std::vector<std::string> World::pipeline() const {
  std::vector<std::string> names;
  for (const Stage* stage : pipeline_) names.push_back(stage->name());
  return names;
}

void World::configure() {
  velocityField_.configure(params_);
  for (const auto& stage : stages_) stage->configure(params_);
}

void World::load(const SceneFile& scene, std::uint64_t seed, std::span<const std::string> overrides) {
  params_.resetToDefaults();
  params_.setAll(scene.parameters, scene.path, "parameters");
  for (const std::string& assignment : overrides) params_.assign(assignment, "--set");
  HeatStage::validate(params_, scene.path);
  LiquidStage::validate(params_, scene.path);
  const LiquidSettings liquid = LiquidStage::bindings().read(params_);
  liquidMode_ = liquid.enabled;
  pipeline_ = liquidMode_ ? liquidPipeline_ : gasPipeline_;
  surface_->setSolids({});
  if (scene.emitters.is_array()) {
    for (std::size_t n = 0; n < scene.emitters.size(); ++n) {
      const bool isLiquid = isLiquidEmitter(scene.emitters[n]);
      if (isLiquid != liquidMode_) {
        throw InputError(
            describe(scene.path, "emitters[" + std::to_string(n) + "].type",
                     liquidMode_ ? "must be liquid_box or liquid_ball with liquid.model = flip"
                                 : "liquid_box and liquid_ball need parameters.liquid.model = flip"),
            {"liquid.model"});
      }
    }
  }
  if (liquidMode_ && scene.operations.is_array() && !scene.operations.empty()) {
    throw InputError(
        describe(scene.path, "operations",
                 "particle operations are not available for a liquid (liquid.model = flip): its box "
                 "is closed and its particles are neither emitted nor removed"),
        {"liquid.model"});
  }
  SceneBodies sceneBodies = readBodies(scene.bodies, scene.path);
  const std::optional<Plane> wall = sceneBodies.plane;
  velocityField_.setWall(wall);
  walls_->setWall(wall);
  diffusion_->setWall(wall);
  diagnostics_->setWall(liquidMode_ ? std::nullopt : wall);
  Vortons v;
  float maxExcess = emitScene(scene.emitters, scene.path, v, seed, budget_);
  loadBodies(std::move(sceneBodies), v, scene.path);
  ops_.load(liquidMode_ ? nlohmann::json::array() : scene.operations, scene.path, seed, budget_);
  opsJson_ = liquidMode_ ? nlohmann::json::array() : scene.operations;
  opsFile_ = scene.path;
  seed_ = seed;
  Tracers t;
  ops_.emitInitial(v, t);
  initialVelocity_.clear();
  if (liquidMode_) {
    // The liquid's box and solids, its particles, and a surface grid whose points are its cell centres.
    const LiquidDomain domain = LiquidStage::domainOf(liquid);
    const BodySystem* bodies = &bodies_;
    auto solid = [bodies, wall](const glm::vec3& x) {
      float d = wall ? wall->distance(x) : 1e30f;
      for (const Body& b : bodies->bodies()) d = std::min(d, b.distance(x));
      return d;
    };
    // The velocity of the nearest solid's material: a kinematic body's, or zero for the plane.
    auto solidVelocity = [bodies, wall](const glm::vec3& x) {
      float nearest = wall ? wall->distance(x) : 1e30f;
      glm::vec3 u(0.0f);
      for (const Body& b : bodies->bodies()) {
        const float d = b.distance(x);
        if (d < nearest) {
          nearest = d;
          u = b.pointVelocity(x);
        }
      }
      return u;
    };
    liquid_->configure(params_);
    liquid_->setSolids(domain, solid, solidVelocity, &bodies_);
    LiquidEmission emission;
    emission.domain = domain;
    emission.densityExcess = liquid.density - VorticitySource::bindings().read(params_).ambientDensity;
    emission.solid = solid;
    emitLiquid(scene.emitters, scene.path, emission, seed, budget_, v, initialVelocity_);
    maxExcess = emission.densityExcess;
    if (wall || !bodies_.empty())
      surface_->setSolids({solid, domain.min, domain.max(), 0.5f * domain.h});
    else
      surface_->setSolids({});
    if (!params_.isSet("grid.mode")) params_.setChoice("grid.mode", "fixed");
    if (!params_.isSet("grid.spacing")) params_.setReal("grid.spacing", domain.h);
    if (!params_.isSet("grid.min")) params_.setVec3("grid.min", domain.min + glm::vec3(0.5f * domain.h));
    if (!params_.isSet("grid.max")) params_.setVec3("grid.max", domain.max() - glm::vec3(0.49f * domain.h));
  }
  // Emitted vortons and burning fuel's expansion add kinetic energy that no budget accounts for. With
  // bodies the diagnostics' energy (the vorticity's, in free space or the plane's half-space) leaves out
  // their no-through flow, and moving bodies do work on the fluid: no energy check applies. A liquid's
  // energy is not the vorticity's at all.
  health_->setEnergyInjected(ops_.emitsVortons() ||
                             std::any_of(v.fuel.begin(), v.fuel.end(), [](double y) { return y > 0.0; }));
  health_->setEnergyDefined(bodies_.empty() && !liquidMode_);
  initialTracers_ = t;
  state_.tracers = std::move(t);
  if (maxExcess > 0.0f) params_.setDefault("surface.threshold", 0.5 * maxExcess);
  const SurfaceStageSettings grid = SurfaceStage::bindings().read(params_);
  const glm::vec3 lo = grid.gridMin, hi = grid.gridMax;
  if (grid.fixedGrid && !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z)) {
    throw InputError(describe(scene.path, "parameters.grid.max", "must exceed grid.min in every component"));
  }
  initial_ = v;
  setVortons(std::move(v), initialVelocity_);
}

void World::loadBodies(SceneBodies scene, const Vortons& v, const std::string& file) {
  float spacing = WallsStage::bindings().read(params_).panelSpacing;
  if (spacing <= 0.0f) {
    std::vector<float> r(v.radius.begin(), v.radius.end());
    if (r.empty()) {
      spacing = 0.05f;
    } else {
      std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
      spacing = r[r.size() / 2];
    }
  }
  try {
    // The automatic spacing keeps each body under about 3000 collocation points.
    bodies_.load(std::move(scene), spacing,
                 WallsStage::bindings().read(params_).panelSpacing > 0.0f ? 0 : 3000);
  } catch (const InputError& e) {
    throw InputError(describe(file, "bodies", e.what()), {"walls.panel_spacing"});
  }
  initialBodies_ = bodies_.bodies();
  velocityField_.setBodies(&bodies_);
  walls_->setBodies(&bodies_);
  diffusion_->setBodies(&bodies_.bodies());
  remesh_->setBodies(&bodies_.bodies(), bodies_.empty() ? 0.0f : bodies_.spacing());
  bodyViews_ = bodies_.views();
}

void World::placeBody(std::size_t i, const glm::vec3& position, const glm::vec3& velocity) {
  if (i >= bodies_.bodies().size()) return;
  bodies_.place(i, position, bodies_.bodies()[i].orientation, velocity);
  bodyViews_ = bodies_.views();
  if (liquidMode_) liquid_->moveSolids();
}

void World::setVortons(Vortons v, std::vector<glm::vec3> velocity) {
  if (liquidMode_) {
    velocity.resize(v.size(), glm::vec3(0.0f));
    state_.velocity = std::move(velocity);
    state_.gradient.clear();  // APIC's velocity gradients start at zero
  }
  state_.vortons = std::move(v);
  state_.stats = StepStats{};
  profiler_.clear();
  rebuildState();
}

void World::reset() {
  ops_.load(opsJson_, opsFile_, seed_, budget_);
  Vortons v;
  Tracers t;
  ops_.emitInitial(v, t);  // re-advances the operations' random streams exactly as load did
  state_.tracers = initialTracers_;
  bodies_.setStates(initialBodies_);
  bodyViews_ = bodies_.views();
  if (liquidMode_) liquid_->moveSolids();
  setVortons(initial_, initialVelocity_);
}

// The step-0 state: the stages after the particles move, run once on the particles as they are.
void World::rebuildState() {
  rebuildDerived();
  health_->start(state_);
}

void World::rebuildDerived() {
  profiler_.beginFrame();
  configure();
  velocityField_.setFreeStream(ops_.wind(ParticleTarget::Vortons));
  StepContext context{profiler_};
  if (liquidMode_) {
    surface_->run(state_, context);
    diagnostics_->run(state_, context);
    return;
  }
  walls_->run(state_, context);
  buoyancy_->run(state_, context);
  surface_->run(state_, context);
  velocityStage_->run(state_, context);
  diagnostics_->run(state_, context);
}

void World::step() {
  profiler_.beginFrame();
  configure();
  StepContext context{profiler_};
  for (Stage* stage : pipeline_) stage->run(state_, context);
  if (!bodies_.empty()) bodyViews_ = bodies_.views();
}

namespace {
nlohmann::json vec(const glm::vec3& v) {
  return {v.x, v.y, v.z};
}
}  // namespace

nlohmann::json World::statsJson() const {
  const StepStats& s = state_.stats;
  const Diagnostics& d = s.diagnostics;
  nlohmann::json j;
  j["step"] = s.step;
  j["time"] = s.time;
  j["dt"] = s.dt;
  j["vortons"] = state_.vortons.size();
  j["tracers"] = state_.tracers.size();
  j["stage_ms"] = profiler_.currentFrameJson();
  j["total_vorticity"] = vec(d.totalVorticity);
  j["linear_impulse"] = vec(d.linearImpulse);
  j["angular_impulse"] = vec(d.angularImpulse);
  j["kinetic_energy"] = liquidMode_ ? s.liquid.kineticEnergy : d.kineticEnergy;
  j["enstrophy"] = d.enstrophy;
  j["buoyancy_work"] = s.buoyancyWork;
  j["max_vorticity"] = d.maxVorticity;
  j["centroid"] = vec(d.centroid);
  j["liquid_volume"] = s.liquidVolume;
  j["sdf_ms"] = s.surface.identifyMs + s.surface.fillMs;
  j["mass"] = d.mass;
  j["grid_mass"] = s.gridMass;
  j["has_surface"] = s.surface.hasSurface;
  j["eikonal_iterations"] = s.surface.iterations;
  j["divergence"] = {s.divergenceBefore, s.divergenceAfter};
  j["grid"] = {s.gridShape.nx, s.gridShape.ny, s.gridShape.nz};
  const ThermoStepStats& t = s.thermo;
  j["heat"] = t.totals.heat;
  j["fuel_mass"] = t.totals.fuel;
  j["smoke_mass"] = t.totals.smoke;
  j["max_temperature"] = t.totals.maxTemperature;
  j["heat_released"] = t.totalHeatReleased;
  j["fuel_burned"] = t.totalFuelBurned;
  j["burning"] = t.burning;
  j["body_heat"] = t.bodyHeat;
  if (liquidMode_) {
    const FlipStats& l = s.liquid;
    j["liquid"] = {{"cells", l.liquidCells},
                   {"pressure_iterations", l.iterations},
                   {"pressure_residual", l.residual},
                   {"max_speed", l.maxSpeed},
                   {"max_curvature", l.maxCurvature},
                   {"max_compression", l.maxCompression},
                   {"relax_iterations", l.densityIterations},
                   {"viscosity_iterations", l.viscosityIterations}};
  }
  if (!bodies_.empty()) {
    nlohmann::json bodies = nlohmann::json::array();
    for (const Body& b : bodies_.bodies()) {
      nlohmann::json body = {{"name", b.name}, {"position", vec(b.position)}, {"velocity", vec(b.velocity)}};
      if (b.temperature > 0.0) body["temperature"] = b.temperature;
      bodies.push_back(body);
    }
    j["bodies"] = bodies;
  }
  return j;
}

FrameView World::frameView() const {
  FrameView f;
  f.sdf = &state_.sdf;
  f.density = &state_.density;
  f.hasSurface = state_.stats.surface.hasSurface;
  const float maxDistance = SurfaceStage::bindings().read(params_).maxDistance;
  f.sdfMaxDistance = maxDistance > 0.0f ? maxDistance : 0.0f;
  f.vortonPositions = state_.vortons.position;
  f.vortonVorticity = state_.vorticityMagnitude;
  f.tracerPositions = state_.tracers.position;
  // The tracers' velocity grid (when tracers use one) doubles as the velocity-arrow overlay's field.
  f.velocity = state_.velocityGrid.empty() ? nullptr : &state_.velocityGrid;
  auto volume = [](const UniformGrid<float>& g) { return g.empty() ? nullptr : &g; };
  f.temperature = volume(state_.temperature);
  f.smoke = volume(state_.smoke);
  f.flame = volume(state_.flame);
  f.ambientTemperature = float(HeatStage::read(params_).thermo.ambientTemperature);
  f.bodies = bodyViews_;
  f.step = state_.stats.step;
  f.time = state_.stats.time;
  return f;
}

}  // namespace eddy
