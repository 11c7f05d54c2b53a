#include "sim/stages/velocity_field.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"
#include "sim/velocity/poisson_solver.h"

namespace eddy {

VelocityOptions VelocitySettings::options() const {
  VelocityOptions o;
  o.core = core;
  o.theta = theta;
  o.leafSize = leafSize;
  o.gridSpacing = gridSpacing;
  o.gridFactor = gridFactor;
  return o;
}

VelocityField::VelocityField() = default;
VelocityField::~VelocityField() = default;

const ParameterBindings<VelocitySettings>& VelocityField::bindings() {
  using S = VelocitySettings;
  static const auto b =
      ParameterBindings<S>()
          .choice(
              "velocity.solver", &S::solver, velocitySolverNames(),
              "How velocity is computed from vorticity (direct: O(N^2) Biot-Savart, Rosenhead-Moore core).")
          .choice("velocity.core", &S::core, cores(),
                  "Regularized core of the Biot-Savart kernel: rosenhead_moore (low-order algebraic) or "
                  "gaussian.")
          .real("velocity.theta", &S::theta, 0.0, 0.9, "",
                "Treecode opening ratio: source cell B is translated into target cell A's expansion when "
                "(rho_A + r_B) < theta d (radii of the spheres holding their points, d between centres). 0.5 "
                "keeps even random vorticity within 1e-3 of direct; smooth fields stay within 1e-3 at 0.8, "
                "about 2.5x faster.")
          .integer("velocity.leaf_size", &S::leafSize, 1, 1024, "points",
                   "Treecode: most vortons (or targets) in a leaf cell; leaves near each other are summed "
                   "directly.")
          .real("velocity.grid_spacing", &S::gridSpacing, 0.0, 10.0, "m",
                "Poisson solver cell size; 0 picks it from the vortons' core radii.")
          .real("velocity.grid_factor", &S::gridFactor, 0.1, 4.0, "",
                "Poisson cell size in core radii when velocity.grid_spacing is 0: 0.4 keeps even random "
                "vorticity within 1e-2 of direct; smooth fields (a drop, a ring) stay within 1e-2 near 1.2 "
                "at a ~25x smaller grid.");
  return b;
}

void VelocityField::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  if (!solver_ || solverName_ != settings_.solver) {
    solver_ = makeVelocitySolver(settings_.solver);
    solverName_ = settings_.solver;
    stale_ = true;
    latticeAtVortons_ = false;
  }
  solver_->configure(settings_.options());
}

const Vortons& VelocityField::withWall(const Vortons& sources) {
  if (!wall_) return sources;
  withImages(sources, *wall_, imaged_);
  return imaged_;
}

void VelocityField::evaluate(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> u,
                             std::span<glm::mat3> g, Profiler& profiler, double flowTime) {
  if (!bodies_) {
    solver_->computeVelocity(sources, at, u, g);
    return;
  }
  // One solve at the targets, the bodies' collocation points and the dynamic bodies' centroids together
  // (one tree or one lattice).
  const std::span<const glm::vec3> colloc = bodies_->collocationPoints();
  const std::vector<glm::vec3> probes =
      flowTime >= 0.0 && !g.empty() ? bodies_->flowPoints() : std::vector<glm::vec3>();
  combined_.assign(at.begin(), at.end());
  combined_.insert(combined_.end(), colloc.begin(), colloc.end());
  combined_.insert(combined_.end(), probes.begin(), probes.end());
  combinedVelocity_.resize(combined_.size());
  if (!g.empty()) combinedGradient_.resize(combined_.size());
  solver_->computeVelocity(sources, combined_, combinedVelocity_,
                           g.empty() ? std::span<glm::mat3>() : std::span<glm::mat3>(combinedGradient_));
  auto scope = profiler.scope("bodies");
  if (!probes.empty()) {
    const std::size_t first = at.size() + colloc.size();
    std::vector<glm::vec3> flow(combinedVelocity_.begin() + std::ptrdiff_t(first), combinedVelocity_.end());
    for (glm::vec3& f : flow) f += freeStream_;
    bodies_->sampleFlow(flowTime, flow, std::span<const glm::mat3>(combinedGradient_).subspan(first));
  }
  bodies_->solve(std::span<const glm::vec3>(combinedVelocity_).subspan(at.size(), colloc.size()),
                 freeStream_);
  std::copy_n(combinedVelocity_.begin(), at.size(), u.begin());
  if (!g.empty()) std::copy_n(combinedGradient_.begin(), at.size(), g.begin());
  bodies_->addVelocity(std::span<const glm::vec3>(combined_).first(at.size()), u, g);
}

void VelocityField::atVortons(const Vortons& sources, bool isState, std::vector<glm::vec3>& u,
                              std::vector<glm::mat3>& g, Profiler& profiler, std::int64_t step, double time) {
  auto scope = profiler.scope("velocity");
  u.resize(sources.size());
  g.resize(sources.size());
  evaluate(withWall(sources), sources.position, u, g, profiler, isState ? time : -1.0);
  latticeAtVortons_ = isState;
  bodiesAtState_ = isState;
  if (isState) stale_ = false;
  checkFinite(u, "velocity", step);
}

void VelocityField::atPoints(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> out,
                             Profiler& profiler) {
  auto scope = profiler.scope("tracers");
  evaluate(withWall(sources), at, out, {}, profiler);
  latticeAtVortons_ = false;
  bodiesAtState_ = false;
}

void VelocityField::fillTracerGrid(const Vortons& vortons, std::span<const glm::vec3> tracers, float h,
                                   std::size_t maxPoints, UniformGrid<glm::vec3>& grid, std::int64_t step,
                                   Profiler& profiler) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& x : tracers) {
    lo = glm::min(lo, x);
    hi = glm::max(hi, x);
  }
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
  if (count > maxPoints) {
    throw InputError(describe("", "tracers.grid_spacing",
                              "the tracer velocity grid would need " + std::to_string(count) +
                                  " points, more than grid.max_points = " + std::to_string(maxPoints) +
                                  "; increase tracers.grid_spacing or raise grid.max_points"),
                     {"tracers.grid_spacing", "grid.spacing", "grid.max_points"});
  }
  g.shape = {dims[0], dims[1], dims[2]};
  grid.reshape(g);
  gridPoints_.resize(count);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) gridPoints_[g.index(i, j, k)] = g.position(i, j, k);
  // poisson: asking the solver for the whole tracer box would stretch the vortons' lattice (h = 0.4 delta by
  // default) over it, some 20 times a vorton solve. Instead the grid points inside the lattice of the solve
  // at x_n that just ran (the end of the previous step) read it directly: no new solve, the full accuracy.
  // The rest (away from the vortons, where the field is smooth) come from a second poisson solve on a
  // lattice no finer than the tracer grid (own buffers and cached kernel spectra). (Should the last solve
  // not be at x_n, e.g. right after a switch from tracers.velocity = direct, every point takes the second
  // solve.)
  if (auto* main = dynamic_cast<PoissonSolver*>(solver_.get())) {
    std::span<glm::vec3> out = grid.values();
    covered_.assign(count, 0);
    const std::size_t inside = latticeAtVortons_ ? main->sampleLastSolve(gridPoints_, out, covered_) : 0;
    farPoints_.clear();
    for (std::size_t i = 0; i < count; ++i)
      if (!covered_[i]) farPoints_.push_back(gridPoints_[i]);
    if (inside < count) {
      if (!farSolver_) farSolver_ = std::make_unique<PoissonSolver>();
      VelocityOptions o = settings_.options();
      o.gridSpacing = std::max({o.gridSpacing, main->gridSpacing(), h});
      farSolver_->setStencil(4);  // M4': the grid is sampled trilinearly; 3x cheaper, same error here
      farSolver_->configure(o);
      farVelocity_.resize(farPoints_.size());
      farSolver_->computeVelocity(withWall(vortons), farPoints_, farVelocity_);
      for (std::size_t i = 0, o2 = 0; i < count; ++i)
        if (!covered_[i]) out[i] = farVelocity_[o2++];
    }
    if (bodies_) {
      // The bodies' sources as fitted to x_n's vortons (refitted when the last solve was elsewhere).
      if (!bodiesAtState_) {
        const std::span<const glm::vec3> colloc = bodies_->collocationPoints();
        combinedVelocity_.resize(colloc.size());
        solver_->computeVelocity(withWall(vortons), colloc, combinedVelocity_);
        bodies_->solve(combinedVelocity_, freeStream_);
        bodiesAtState_ = true;
        latticeAtVortons_ = false;
      }
      auto scope = profiler.scope("bodies");
      bodies_->addVelocity(gridPoints_, out);
    }
  } else {
    evaluate(withWall(vortons), gridPoints_, grid.values(), {}, profiler);
    bodiesAtState_ = true;
  }
  checkFinite(grid.values(), "tracers", step);
}

}  // namespace eddy
