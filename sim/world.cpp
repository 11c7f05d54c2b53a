#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/dynamics/pse.h"
#include "sim/dynamics/vorticity_rate.h"
#include "sim/emitters.h"
#include "sim/tracer_advection.h"
#include "sim/velocity/poisson_solver.h"

namespace eddy {

struct World::Settings {
  double dt, cfl;
  int stages;
  bool tracersDirect;
  float tracerSpacing;
  std::string solver;
  VelocityOptions velocity;
  double gridFactor;  // poisson: h / delta of the automatic spacing
  VorticitySettings vorticity;
  float kernelScale;
  bool fixedGrid;
  GridFit fit;
  glm::vec3 gridMin, gridMax;
  SurfaceSettings surface;
  float viscosity, densityDiffusivity;
  int remeshPeriod;
  float remeshSpacing, remeshThreshold;
  bool project;
  HealthSettings health;
};

World::World() {
  declareParameters(params_);
}
World::~World() = default;

void World::declareParameters(ParameterSet& p) {
  p.declareReal("time.dt", 0.01, 1e-5, 1.0, "s", "Largest time step; the CFL cap may take a smaller one.");
  p.declareChoice("time.integrator", "rk2", {"rk2", "rk3"},
                  "Explicit Runge-Kutta scheme: rk2 (midpoint, 2 velocity evaluations) or rk3 (Kutta, 3).");
  p.declareReal("time.cfl", 0.5, 0.0, 5.0, "",
                "Courant number: dt <= cfl * min(core radius) / max|u| and dt <= cfl / max|grad u| (the "
                "Lagrangian stability bound); 0 turns the cap off (only to demonstrate an unstable run).");
  p.declareChoice(
      "velocity.solver", "direct", velocitySolverNames(),
      "How velocity is computed from vorticity (direct: O(N^2) Biot-Savart, Rosenhead-Moore core).");
  p.declareChoice(
      "velocity.core", "rosenhead_moore", coreNames(),
      "Regularized core of the Biot-Savart kernel: rosenhead_moore (low-order algebraic) or gaussian.");
  p.declareReal("velocity.theta", VelocityOptions{}.theta, 0.0, 0.9, "",
                "Treecode opening ratio: source cell B is translated into target cell A's expansion when "
                "(rho_A + r_B) < theta d (radii of the spheres holding their points, d between centres). 0.5 "
                "keeps even random vorticity within 1e-3 of direct; smooth fields stay within 1e-3 at 0.8, "
                "about 2.5x faster.");
  p.declareInt(
      "velocity.leaf_size", VelocityOptions{}.leafSize, 1, 1024, "points",
      "Treecode: most vortons (or targets) in a leaf cell; leaves near each other are summed directly.");
  p.declareReal("velocity.grid_spacing", 0.0, 0.0, 10.0, "m",
                "Poisson solver cell size; 0 picks it from the vortons' core radii.");
  p.declareReal("velocity.grid_factor", PoissonSolver::kAutoSpacing, 0.1, 4.0, "",
                "Poisson cell size in core radii when velocity.grid_spacing is 0: 0.4 keeps even random "
                "vorticity within 1e-2 of direct; smooth fields (a drop, a ring) stay within 1e-2 near 1.2 "
                "at a ~25x smaller grid.");
  p.declareChoice("tracers.velocity", "grid", {"grid", "direct"},
                  "How tracers get velocity: grid (the solver fills a velocity grid once per step, sampled "
                  "trilinearly) or direct (the solver at every tracer at every stage).");
  p.declareReal("tracers.grid_spacing", 0.0, 0.0, 10.0, "m",
                "Cell size of the tracers' velocity grid; 0 = twice grid.spacing.");
  p.declareBool("vorticity.stretching", true,
                "Vortex stretching and tilting (omega . grad) u at the physical rate.");
  p.declareChoice("vorticity.stretching_scheme", "transpose", {"transpose", "classical", "mixed"},
                  "Discrete stretching term: transpose (grad u)^T omega conserves total vorticity exactly; "
                  "classical (omega . grad) u; mixed, their mean.");
  p.declareReal("vorticity.baroclinic", 1.0, 0.0, 100.0, "",
                "Scale of baroclinic generation (grad rho x g) / rho0; 1 is physical, 0 turns buoyancy off.");
  p.declareVec3("fluid.gravity", glm::vec3(0.0f, -9.81f, 0.0f), -1000.0, 1000.0, "m/s^2",
                "Gravitational acceleration.");
  p.declareReal("fluid.ambient_density", 1000.0, 1e-3, 1e5, "kg/m^3",
                "Density of the ambient fluid (rho0 of the Boussinesq approximation).");
  p.declareReal("fluid.viscosity", 0.0, 0.0, 10.0, "m^2/s",
                "Kinematic viscosity: vorticity diffuses by particle strength exchange (0 = inviscid).");
  p.declareReal("fluid.density_diffusivity", 0.0, 0.0, 10.0, "m^2/s",
                "Diffusivity of the vortons' density excess, by the same particle strength exchange.");
  p.declareInt("remesh.period", 10, 0, 100000, "steps",
               "Redistribute the vortons onto a lattice (M4' kernel) every this many steps; 0 = never (the "
               "particles then drift apart and the run goes unstable within some hundred steps).");
  p.declareReal("remesh.spacing", 0.0, 0.0, 10.0, "m",
                "Lattice spacing of remeshing; 0 = the largest core radius.");
  p.declareReal(
      "remesh.threshold", 1e-2, 0.0, 1.0, "",
      "Lattice vortons whose strength and density are below this fraction of the largest are dropped "
      "(the kept ones then get back the dropped total strength, impulse and mass).");
  p.declareBool("remesh.project", true,
                "After each remesh, project the lattice vorticity onto its divergence-free part (omega <- "
                "omega - grad phi), so the particle field stays the curl of a velocity.");
  p.declareBool(
      "health.check", true,
      "Stop the run (exit 1) when kinetic energy turns negative, exceeds its budget (initial energy "
      "plus buoyancy work) by more than health.energy_growth, or dt falls below time.dt's minimum.");
  p.declareReal("health.energy_growth", 0.5, 0.0, 1e3, "",
                "Allowed relative excess of kinetic energy over its budget before the run is stopped. A "
                "blow-up exceeds it by orders of magnitude; a coarse buoyant scene's budget closes only to "
                "10-20 % (the baroclinic source comes from the density grid, the work from the vortons).");
  p.declareReal("health.max_strain_step", 5.0, 0.1, 1e3, "",
                "Largest dt * max|grad u| a step may take before the run is stopped (the CFL cap keeps it at "
                "time.cfl).");
  p.declareReal("splat.kernel_scale", 2.0, 0.5, 8.0, "",
                "Support radius of a vorton's density splat, in multiples of its core radius.");
  p.declareChoice("grid.mode", "fit", {"fit", "fixed"},
                  "fit: the density grid follows the vortons each step; fixed: grid.min to grid.max.");
  p.declareReal("grid.spacing", 0.02, 1e-4, 10.0, "m", "Cell size of the density and signed-distance grids.");
  p.declareInt("grid.padding", 4, 0, 256, "cells",
               "Empty cells kept around the vortons' splat support (fit mode).");
  p.declareInt("grid.max_points", 32 << 20, 8, std::int64_t(1) << 30, "points",
               "Largest grid allowed (memory guard: each point costs about 16 bytes).");
  p.declareVec3("grid.min", glm::vec3(-1.0f), -1e4, 1e4, "m", "Lower corner of the fixed grid.");
  p.declareVec3("grid.max", glm::vec3(1.0f), -1e4, 1e4, "m", "Upper corner of the fixed grid.");
  p.declareReal("surface.threshold", 0.5, -1e6, 1e6, "kg/m^3",
                "Density excess on the liquid surface; defaults to half the largest emitted density excess.");
  p.declareChoice("surface.inside", "dense", {"dense", "light"},
                  "Which side of the threshold is liquid: dense (a drop) or light (a bubble).");
  p.declareReal("surface.max_distance", 0.0, 0.0, 1e6, "m",
                "Clamp of the signed distance field (a narrow band); 0 means unbounded.");
  p.declareReal("surface.tolerance", 1e-4, 1e-7, 1.0, "cells",
                "Eikonal convergence tolerance, in cell widths.");
  p.declareInt("surface.max_iterations", 64, 1, 100000, "", "Cap on rounds of 8 fast sweeps.");
  const auto strategies = LiquidSurface::strategies();
  p.declareChoice(
      "surface.strategy", SurfaceSettings{}.strategy, strategies,
      "Distance fill: feature_transform (exact Euclidean, fastest) or a fast-sweeping Eikonal schedule.");
}

World::Settings World::readSettings() const {
  Settings s;
  const ParameterSet& p = params_;
  s.dt = p.real("time.dt");
  s.cfl = p.real("time.cfl");
  s.stages = p.choice("time.integrator") == "rk3" ? 3 : 2;
  s.tracersDirect = p.choice("tracers.velocity") == "direct";
  s.tracerSpacing = float(p.real("tracers.grid_spacing"));
  if (s.tracerSpacing <= 0.0f) s.tracerSpacing = 2.0f * float(p.real("grid.spacing"));
  s.solver = p.choice("velocity.solver");
  s.velocity.core = parseCore(p.choice("velocity.core"));
  s.velocity.theta = float(p.real("velocity.theta"));
  s.velocity.leafSize = int(p.integer("velocity.leaf_size"));
  s.velocity.gridSpacing = float(p.real("velocity.grid_spacing"));
  s.gridFactor = p.real("velocity.grid_factor");
  s.vorticity.stretching = p.flag("vorticity.stretching");
  s.vorticity.scheme = parseStretchingScheme(p.choice("vorticity.stretching_scheme"));
  s.vorticity.baroclinicScale = float(p.real("vorticity.baroclinic"));
  s.vorticity.gravity = p.vec3("fluid.gravity");
  s.vorticity.ambientDensity = float(p.real("fluid.ambient_density"));
  s.kernelScale = float(p.real("splat.kernel_scale"));
  s.fixedGrid = p.choice("grid.mode") == "fixed";
  s.fit.spacing = float(p.real("grid.spacing"));
  s.fit.paddingCells = int(p.integer("grid.padding"));
  s.fit.maxPoints = std::size_t(p.integer("grid.max_points"));
  s.gridMin = p.vec3("grid.min");
  s.gridMax = p.vec3("grid.max");
  s.surface.threshold = float(p.real("surface.threshold"));
  s.surface.liquidIsDense = p.choice("surface.inside") == "dense";
  const double maxDistance = p.real("surface.max_distance");
  s.surface.maxDistance = maxDistance > 0 ? float(maxDistance) : std::numeric_limits<float>::infinity();
  s.surface.tolerance = float(p.real("surface.tolerance"));
  s.surface.maxIterations = int(p.integer("surface.max_iterations"));
  s.surface.strategy = p.choice("surface.strategy");
  s.viscosity = float(p.real("fluid.viscosity"));
  s.densityDiffusivity = float(p.real("fluid.density_diffusivity"));
  s.remeshPeriod = int(p.integer("remesh.period"));
  s.remeshSpacing = float(p.real("remesh.spacing"));
  s.remeshThreshold = float(p.real("remesh.threshold"));
  s.project = p.flag("remesh.project");
  s.health.enabled = p.flag("health.check");
  s.health.energyGrowth = p.real("health.energy_growth");
  s.health.minDt = p.spec("time.dt").minimum;
  s.health.maxStrainStep = p.real("health.max_strain_step");
  s.health.energyInjected = opsInjectEnergy_;
  return s;
}

void World::load(const SceneFile& scene, std::uint64_t seed, std::span<const std::string> overrides) {
  params_.resetToDefaults();
  params_.setAll(scene.parameters, scene.path, "parameters");
  for (const std::string& assignment : overrides) params_.assign(assignment, "--set");
  Vortons v;
  const float maxExcess = emitScene(scene.emitters, scene.path, v, seed, budget_);
  ops_.load(scene.operations, scene.path, seed, budget_);
  opsJson_ = scene.operations;
  opsInjectEnergy_ = false;
  for (const auto& op : scene.operations) {
    const std::string type = op.value("type", "");
    if (type == "jet" || (type == "emit" && op.value("target", "tracers") == "vortons"))
      opsInjectEnergy_ = true;
  }
  opsFile_ = scene.path;
  seed_ = seed;
  Tracers t;
  ops_.emitInitial(v, t);
  initialTracers_ = t;
  tracers_ = std::move(t);
  if (maxExcess > 0.0f) params_.setDefault("surface.threshold", 0.5 * maxExcess);
  const glm::vec3 lo = params_.vec3("grid.min"), hi = params_.vec3("grid.max");
  if (params_.choice("grid.mode") == "fixed" && !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z)) {
    throw InputError(describe(scene.path, "parameters.grid.max", "must exceed grid.min in every component"));
  }
  initial_ = v;
  setVortons(std::move(v));
}

void World::setVortons(Vortons v) {
  vortons_ = std::move(v);
  stats_ = StepStats{};
  profiler_.clear();
  rebuildState();
}

void World::reset() {
  ops_.load(opsJson_, opsFile_, seed_, budget_);
  Vortons v;
  Tracers t;
  ops_.emitInitial(v, t);  // re-advances the operations' random streams exactly as load did
  tracers_ = initialTracers_;
  setVortons(initial_);
}

void World::rebuildState() {
  profiler_.beginFrame();
  const Settings s = readSettings();
  updateSurface(s);
  computeVelocity(s, vortons_);
  updateDiagnostics(s);
  initialEnergy_ = stats_.diagnostics.kineticEnergy;
  peakEnergy_ = initialEnergy_;
  stats_.buoyancyWork = 0.0;
  buoyancyPower_ = buoyancyPower(s);
}

// Power of the buoyancy force on the fluid, sum rho'_i V_i g . u_i (W), scaled like the baroclinic term.
double World::buoyancyPower(const Settings& s) const {
  const glm::vec3 g = s.vorticity.gravity * s.vorticity.baroclinicScale;
  double p = 0.0;
  for (std::size_t i = 0; i < vortons_.size() && i < velocity_.size(); ++i)
    p += double(vortons_.densityExcess[i]) * vortons_.volume[i] * glm::dot(g, velocity_[i]);
  return p;
}

void World::checkFinite(std::span<const glm::vec3> values, const char* stage) const {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const glm::vec3& v = values[i];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      throw NonFiniteError("simulation went non-finite in stage '" + std::string(stage) + "' at step " +
                           std::to_string(stats_.step) + " (vorton " + std::to_string(i) +
                           "); try a smaller time.dt or time.cfl");
    }
  }
}

void World::configureSolver(const Settings& s) {
  solver_->configure(s.velocity);
  if (auto* p = dynamic_cast<PoissonSolver*>(solver_.get())) p->setAutoSpacingFactor(s.gridFactor);
}

void World::computeVelocity(const Settings& s, const Vortons& at) {
  auto scope = profiler_.scope("velocity");
  if (!solver_ || solverName_ != s.solver) {
    solver_ = makeVelocitySolver(s.solver);
    solverName_ = s.solver;
  }
  configureSolver(s);
  const bool mid = &at == &midpoint_;
  auto& u = mid ? velocityMid_ : velocity_;
  auto& g = mid ? gradientMid_ : gradient_;
  u.resize(at.size());
  g.resize(at.size());
  solver_->computeVelocity(at, at.position, u, g);
  latticeAtVortons_ = &at == &vortons_;
  checkFinite(u, "velocity");
}

void World::updateSurface(const Settings& s) {
  {
    auto scope = profiler_.scope("splat");
    GridGeometry g;
    if (s.fixedGrid) {
      g = fixedGrid(s.gridMin, s.gridMax, s.fit);
    } else {
      g = fitGrid(vortons_, s.kernelScale, s.fit);
    }
    if (!(density_.geometry() == g)) density_.reshape(g);
    splatter_.splat(vortons_, s.kernelScale, density_);
  }
  const SurfaceStats st = surface_.compute(density_, s.surface, sdf_);
  profiler_.add(profiler_.stage("identify"), st.identifyMs);
  profiler_.add(profiler_.stage("eikonal"), st.fillMs);
  stats_.surface = st;
  stats_.gridShape = density_.shape();
}

void World::updateDiagnostics(const Settings& s) {
  auto scope = profiler_.scope("diagnostics");
  stats_.diagnostics = computeDiagnostics(vortons_, velocity_, s.vorticity.ambientDensity);
  stats_.liquidVolume = liquidVolume(sdf_);
  const float h = density_.spacing();
  double mass = 0.0;
  for (float d : density_.values()) mass += d;
  stats_.gridMass = mass * double(h) * double(h) * double(h);
  tracers_.density.resize(tracers_.size());
  parallel::forEach(
      0, tracers_.size(), [&](std::size_t i) { tracers_.density[i] = density_.sample(tracers_.position[i]); },
      4096);
  omegaMagnitude_.resize(vortons_.size());
  for (std::size_t i = 0; i < vortons_.size(); ++i) omegaMagnitude_[i] = glm::length(vortons_.vorticity[i]);
}

namespace {

// Butcher tableaux: a[i][j] for stage i from stage j, b[j] the weights.
struct Tableau {
  int stages;
  double a[3][3];
  double b[3];
};
constexpr Tableau kMidpoint{2, {{0, 0, 0}, {0.5, 0, 0}, {0, 0, 0}}, {0.0, 1.0, 0.0}};
constexpr Tableau kKutta3{3, {{0, 0, 0}, {0.5, 0, 0}, {-1.0, 2.0, 0}}, {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0}};

}  // namespace

void World::tracerVelocityGrid(const Settings& s) {
  // A grid over the tracers' bounding box (one cell of margin), filled by the solver at x_n.
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& x : tracers_.position) {
    lo = glm::min(lo, x);
    hi = glm::max(hi, x);
  }
  const float h = s.tracerSpacing;
  lo -= h;
  hi += h;
  GridGeometry g;
  g.spacing = h;
  g.origin = lo;
  std::size_t count = 1;
  int dims[3];
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil((hi[a] - lo[a]) / h);
    if (!(cells < 4096)) {
      throw InputError(
          describe("", "tracers.grid_spacing",
                   "the tracers spread over more than 4096 cells along an axis; increase the spacing "
                   "or use tracers.velocity = direct"),
          {"tracers.grid_spacing", "grid.spacing"});
    }
    dims[a] = int(cells) + 1;
    count *= std::size_t(dims[a]);
  }
  if (count > s.fit.maxPoints) {
    throw InputError(describe("", "tracers.grid_spacing",
                              "the tracer velocity grid would need " + std::to_string(count) +
                                  " points, more than grid.max_points = " + std::to_string(s.fit.maxPoints) +
                                  "; increase tracers.grid_spacing or raise grid.max_points"),
                     {"tracers.grid_spacing", "grid.spacing", "grid.max_points"});
  }
  g.shape = {dims[0], dims[1], dims[2]};
  velocityGrid_.reshape(g);
  gridPoints_.resize(count);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) gridPoints_[g.index(i, j, k)] = g.position(i, j, k);
  // poisson: asking the solver for the whole tracer box would stretch the vortons' lattice (h = 0.4 delta by
  // default) over it: 20x a vorton solve (2.4 s a step with 2e5 tracers). Instead the grid points inside the
  // lattice of the solve at x_n that just ran (the end of the previous step) read it directly: no new solve,
  // the full accuracy. The rest (away from the vortons, where the field is smooth) come from a second
  // poisson solve on a lattice no finer than the tracer grid (own buffers and cached kernel spectra).
  // (Should the last solve not be at x_n, e.g. right after a switch from tracers.velocity = direct, every
  // point takes the second solve.)
  if (auto* main = dynamic_cast<PoissonSolver*>(solver_.get())) {
    std::span<glm::vec3> out = velocityGrid_.values();
    covered_.assign(count, 0);
    const std::size_t inside = latticeAtVortons_ ? main->sampleLastSolve(gridPoints_, out, covered_) : 0;
    farPoints_.clear();
    for (std::size_t i = 0; i < count; ++i)
      if (!covered_[i]) farPoints_.push_back(gridPoints_[i]);
    if (inside < count) {
      if (!tracerSolver_) tracerSolver_ = std::make_unique<PoissonSolver>();
      VelocityOptions o = s.velocity;
      o.gridSpacing = std::max({s.velocity.gridSpacing, main->gridSpacing(), h});
      tracerSolver_->setStencil(4);  // M4': the grid is sampled trilinearly; 3x cheaper, same error here
      tracerSolver_->configure(o);
      farVelocity_.resize(farPoints_.size());
      tracerSolver_->computeVelocity(vortons_, farPoints_, farVelocity_);
      for (std::size_t i = 0, o2 = 0; i < count; ++i)
        if (!covered_[i]) out[i] = farVelocity_[o2++];
    }
  } else {
    solver_->computeVelocity(vortons_, gridPoints_, velocityGrid_.values());
  }
  checkFinite(velocityGrid_.values(), "tracers");
}

// Viscous diffusion as explicit Euler sub-steps after advection (operator splitting), each within the PSE
// stability limit dt <= 0.125 eps^2 / nu; eps is the largest core radius, the cutoff 3 eps.
void World::diffuse(const Settings& s, double dt) {
  float eps = 0.0f;
  for (float r : vortons_.radius) eps = std::max(eps, r);
  const float nuMax = std::max(s.viscosity, s.densityDiffusivity);
  const double limit = 0.125 * double(eps) * eps / nuMax;
  const int substeps = std::max(1, int(std::ceil(dt / limit)));
  const float h = float(dt / substeps);
  const std::size_t n = vortons_.size();
  cells_.build(vortons_.position, CellList::cellSizeFor(pseCutoff(eps)));
  pseOmega_.resize(n);
  pseDensity_.resize(n);
  for (int k = 0; k < substeps; ++k) {
    if (s.viscosity > 0.0f) {
      pseRates(vortons_.position, vortons_.volume, vortons_.vorticity, cells_, s.viscosity, eps, pseOmega_);
      for (std::size_t i = 0; i < n; ++i) vortons_.vorticity[i] += h * pseOmega_[i];
    }
    if (s.densityDiffusivity > 0.0f) {
      pseRates(vortons_.position, vortons_.volume, vortons_.densityExcess, cells_, s.densityDiffusivity, eps,
               pseDensity_);
      for (std::size_t i = 0; i < n; ++i) vortons_.densityExcess[i] += h * pseDensity_[i];
    }
  }
  checkFinite(vortons_.vorticity, "diffusion");
}

void World::remesh(const Settings& s) {
  float spacing = s.remeshSpacing;
  if (spacing <= 0.0f) {
    for (float r : vortons_.radius) spacing = std::max(spacing, r);
  }
  RemeshSettings rs;
  rs.spacing = spacing;
  rs.dropThreshold = s.remeshThreshold;
  const StrengthMoments before = strengthMoments(vortons_);
  {
    auto scope = profiler_.scope("remesh");
    remesher_.remesh(vortons_, rs, remeshed_);
    std::swap(vortons_, remeshed_);
  }
  if (s.project) {
    auto scope = profiler_.scope("project");
    ProjectionSettings ps;
    ps.spacing = spacing;
    ps.origin = rs.origin;
    ps.dropThreshold = s.remeshThreshold;
    const ProjectionStats p = projector_.project(vortons_, ps);
    stats_.divergenceBefore = p.divergenceBefore;
    stats_.divergenceAfter = p.divergenceAfter;
  }
  restoreMoments(vortons_, before);
  checkFinite(vortons_.vorticity, "remesh");
}

void World::step() {
  profiler_.beginFrame();
  const Settings s = readSettings();
  const std::size_t n = vortons_.size();
  if (!solver_ || solverName_ != s.solver || velocity_.size() != n) computeVelocity(s, vortons_);
  configureSolver(s);
  const Tableau& tab = s.stages == 3 ? kKutta3 : kMidpoint;

  // CFL cap from the velocity and its gradient at the start of the step.
  double dt = s.dt, strainStep = 0.0;
  {
    float maxU = 0.0f, maxG = 0.0f, minR = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      maxU = std::max(maxU, glm::length(velocity_[i]));
      const glm::mat3& g = gradient_[i];
      maxG = std::max(maxG, std::sqrt(glm::dot(g[0], g[0]) + glm::dot(g[1], g[1]) + glm::dot(g[2], g[2])));
      minR = std::min(minR, vortons_.radius[i]);
    }
    if (s.cfl > 0.0 && maxU > 0.0f) dt = std::min(dt, s.cfl * double(minR) / double(maxU));
    if (s.cfl > 0.0 && maxG > 0.0f) dt = std::min(dt, s.cfl / double(maxG));
    strainStep = dt * double(maxG);
  }

  const glm::vec3 windV = ops_.wind(ParticleTarget::Vortons);
  const glm::vec3 windT = ops_.wind(ParticleTarget::Tracers);
  const std::size_t nt = tracers_.size();
  ku_.resize(3);
  kr_.resize(3);
  kt_.resize(3);
  for (int i = 0; i < tab.stages; ++i) {
    ku_[i].resize(n);
    kr_[i].resize(n);
    kt_[i].resize(nt);
  }
  if (nt > 0 && !s.tracersDirect) {
    auto scope = profiler_.scope("tracers");
    tracerVelocityGrid(s);
  }
  // Stage velocity of the tracers at `positions`, with `sources` the stage's vortons.
  // (Direct mode only: grid mode advects the tracers in one pass after the vortons.)
  const bool tracersDirect = nt > 0 && s.tracersDirect;
  auto tracerStageVelocity = [&](const Vortons& sources, std::span<const glm::vec3> positions,
                                 std::vector<glm::vec3>& out) {
    if (!tracersDirect) return;
    auto scope = profiler_.scope("tracers");
    solver_->computeVelocity(sources, positions, out);
    latticeAtVortons_ = false;
    for (glm::vec3& u : out) u += windT;
    checkFinite(out, "tracers");
  };

  // Stage 0 is the cached velocity at x_n.
  {
    auto scope = profiler_.scope("vorticity");
    vorticityRate(vortons_.position, vortons_.vorticity, gradient_, density_, s.vorticity, kr_[0]);
    checkFinite(kr_[0], "vorticity");
  }
  for (std::size_t i = 0; i < n; ++i) ku_[0][i] = velocity_[i] + windV;
  tracerStageVelocity(vortons_, tracers_.position, kt_[0]);

  for (int st = 1; st < tab.stages; ++st) {
    {
      auto scope = profiler_.scope("advect");
      midpoint_ = vortons_;  // the stage's sources: a full vorton set with moved positions and vorticity
      parallel::forEach(
          0, n,
          [&](std::size_t i) {
            glm::vec3 dx(0.0f), dw(0.0f);
            for (int j = 0; j < st; ++j) {
              const float w = float(dt * tab.a[st][j]);
              dx += w * ku_[j][i];
              dw += w * kr_[j][i];
            }
            midpoint_.position[i] += dx;
            midpoint_.vorticity[i] += dw;
          },
          1024);
      tracerStage_.resize(nt);
      for (std::size_t i = 0; tracersDirect && i < nt; ++i) {
        glm::vec3 dx(0.0f);
        for (int j = 0; j < st; ++j) dx += float(dt * tab.a[st][j]) * kt_[j][i];
        tracerStage_[i] = tracers_.position[i] + dx;
      }
    }
    computeVelocity(s, midpoint_);
    {
      auto scope = profiler_.scope("vorticity");
      vorticityRate(midpoint_.position, midpoint_.vorticity, gradientMid_, density_, s.vorticity, kr_[st]);
      checkFinite(kr_[st], "vorticity");
    }
    for (std::size_t i = 0; i < n; ++i) ku_[st][i] = velocityMid_[i] + windV;
    tracerStageVelocity(midpoint_, tracerStage_, kt_[st]);
  }
  {
    auto scope = profiler_.scope("advect");
    parallel::forEach(
        0, n,
        [&](std::size_t i) {
          glm::vec3 dx(0.0f), dw(0.0f);
          for (int j = 0; j < tab.stages; ++j) {
            const float w = float(dt * tab.b[j]);
            dx += w * ku_[j][i];
            dw += w * kr_[j][i];
          }
          vortons_.position[i] += dx;
          vortons_.vorticity[i] += dw;
        },
        1024);
    for (std::size_t i = 0; tracersDirect && i < nt; ++i) {
      glm::vec3 dx(0.0f);
      for (int j = 0; j < tab.stages; ++j) dx += float(dt * tab.b[j]) * kt_[j][i];
      tracers_.position[i] += dx;
    }
    checkFinite(vortons_.position, "advect");
    checkFinite(vortons_.vorticity, "advect");
  }
  if (nt > 0 && !s.tracersDirect) {
    auto scope = profiler_.scope("tracers");
    advectInField(tracers_.position, dt, s.stages == 3 ? RkScheme::Kutta3 : RkScheme::Midpoint2,
                  [&](const glm::vec3& x) { return velocityGrid_.sample(x) + windT; });
  }
  checkFinite(tracers_.position, "tracers");
  if ((s.viscosity > 0.0f || s.densityDiffusivity > 0.0f) && !vortons_.empty()) {
    auto scope = profiler_.scope("diffusion");
    diffuse(s, dt);
  }
  if (!ops_.empty()) {
    auto scope = profiler_.scope("operations");
    ops_.apply(dt, vortons_, tracers_);
  }
  stats_.step += 1;
  stats_.time += dt;
  stats_.dt = dt;
  if (s.remeshPeriod > 0 && stats_.step % s.remeshPeriod == 0 && !vortons_.empty()) remesh(s);
  updateSurface(s);
  computeVelocity(s, vortons_);
  updateDiagnostics(s);
  {
    auto scope = profiler_.scope("health");
    const double power = buoyancyPower(s);
    stats_.buoyancyWork += 0.5 * (buoyancyPower_ + power) * dt;
    buoyancyPower_ = power;
    HealthInput h;
    h.step = stats_.step;
    h.dt = dt;
    h.strainStep = strainStep;
    h.kineticEnergy = stats_.diagnostics.kineticEnergy;
    h.initialEnergy = initialEnergy_;
    h.buoyancyWork = stats_.buoyancyWork;
    peakEnergy_ = std::max(peakEnergy_, h.kineticEnergy);
    h.peakEnergy = peakEnergy_;
    checkHealth(h, s.health);
  }
}

namespace {
nlohmann::json vec(const glm::vec3& v) {
  return {v.x, v.y, v.z};
}
}  // namespace

nlohmann::json World::statsJson() const {
  const Diagnostics& d = stats_.diagnostics;
  nlohmann::json j;
  j["step"] = stats_.step;
  j["time"] = stats_.time;
  j["dt"] = stats_.dt;
  j["vortons"] = vortons_.size();
  j["tracers"] = tracers_.size();
  j["stage_ms"] = profiler_.currentFrameJson();
  j["total_vorticity"] = vec(d.totalVorticity);
  j["linear_impulse"] = vec(d.linearImpulse);
  j["angular_impulse"] = vec(d.angularImpulse);
  j["kinetic_energy"] = d.kineticEnergy;
  j["enstrophy"] = d.enstrophy;
  j["buoyancy_work"] = stats_.buoyancyWork;
  j["max_vorticity"] = d.maxVorticity;
  j["centroid"] = vec(d.centroid);
  j["liquid_volume"] = stats_.liquidVolume;
  j["sdf_ms"] = stats_.surface.identifyMs + stats_.surface.fillMs;
  j["mass"] = d.mass;
  j["grid_mass"] = stats_.gridMass;
  j["has_surface"] = stats_.surface.hasSurface;
  j["eikonal_iterations"] = stats_.surface.iterations;
  j["divergence"] = {stats_.divergenceBefore, stats_.divergenceAfter};
  j["grid"] = {stats_.gridShape.nx, stats_.gridShape.ny, stats_.gridShape.nz};
  return j;
}

FrameView World::frameView() const {
  FrameView f;
  f.sdf = &sdf_;
  f.density = &density_;
  f.hasSurface = stats_.surface.hasSurface;
  const double maxDistance = params_.real("surface.max_distance");
  f.sdfMaxDistance = maxDistance > 0 ? float(maxDistance) : 0.0f;
  f.vortonPositions = vortons_.position;
  f.vortonVorticity = omegaMagnitude_;
  f.tracerPositions = tracers_.position;
  // The tracers' velocity grid (when tracers use one) doubles as the velocity-arrow overlay's field.
  f.velocity = velocityGrid_.empty() ? nullptr : &velocityGrid_;
  f.step = stats_.step;
  f.time = stats_.time;
  return f;
}

}  // namespace eddy
