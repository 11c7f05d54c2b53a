#include "sim/surface/liquid_surface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/surface/eikonal_solver.h"
#include "sim/surface/feature_transform.h"
#include "sim/surface/surface_identifier.h"
#include "sim/surface/surface_workspace.h"
#include "sim/surface/sweep_strategies.h"
#include "engine/profiler.h"

namespace eddy {

struct LiquidSurface::Impl {
  surface::Workspace ws;
  surface::EikonalSolver solver;
  surface::FeatureTransform featureTransform;
  std::map<std::string, std::unique_ptr<surface::SweepStrategy>>
      strategies;  // created on first use, then kept

  surface::SweepStrategy& strategy(const std::string& name) {
    auto it = strategies.find(name);
    if (it == strategies.end()) it = strategies.emplace(name, surface::makeStrategy(name)).first;
    return *it->second;
  }
};

LiquidSurface::LiquidSurface() : impl_(std::make_unique<Impl>()) {}
LiquidSurface::~LiquidSurface() = default;
LiquidSurface::LiquidSurface(LiquidSurface&&) noexcept = default;
LiquidSurface& LiquidSurface::operator=(LiquidSurface&&) noexcept = default;

namespace {
// Not a sweep schedule: a different fill (see feature_transform.h), selected by the same setting.
constexpr const char* kFeatureTransform = "feature_transform";
}  // namespace

std::vector<std::string> LiquidSurface::strategies() {
  std::vector<std::string> names = surface::strategyNames();
  names.emplace_back(kFeatureTransform);
  return names;
}

namespace {

void validate(const UniformGrid<float>& density, const SurfaceSettings& s) {
  if (!std::isfinite(s.threshold)) throw InputError(describe("", "threshold", "must be a finite number"));
  if (!(s.maxDistance > 0.0f)) throw InputError(describe("", "max_distance", "must be > 0 (or infinity)"));
  if (!(s.tolerance >= 0.0f) || !std::isfinite(s.tolerance))
    throw InputError(describe("", "tolerance", "must be finite and >= 0"));
  if (s.maxIterations < 1 || s.maxIterations > 100000)
    throw InputError(describe("", "max_iterations", "must be in [1, 100000]"));
  if (s.blockSize < 2 || s.blockSize > 256)
    throw InputError(describe("", "block_size", "must be in [2, 256]"));
  if (!(density.spacing() > 0.0f) || !std::isfinite(density.spacing()))
    throw InputError(describe("", "spacing", "must be finite and > 0"));
  const GridShape& g = density.shape();
  if (g.nx < 1 || g.ny < 1 || g.nz < 1)
    throw InputError(describe("", "density", "grid must have >= 1 point per axis"));
  if (g.count() >= std::size_t(1) << 31)
    throw InputError(describe("", "density", "grid must have fewer than 2^31 points"));
}

}  // namespace

SurfaceStats LiquidSurface::compute(const UniformGrid<float>& density, const SurfaceSettings& settings,
                                    UniformGrid<float>& sdf) {
  validate(density, settings);
  const bool featureTransform = settings.strategy == kFeatureTransform;
  if (!featureTransform) {
    const std::vector<std::string> sweeps = surface::strategyNames();
    if (std::find(sweeps.begin(), sweeps.end(), settings.strategy) == sweeps.end()) {
      std::string known;
      for (const auto& name : strategies()) known += (known.empty() ? "" : ", ") + name;
      throw InputError(
          describe("", "strategy", "unknown strategy '" + settings.strategy + "'; known: " + known));
    }
  }
  surface::Workspace& ws = impl_->ws;
  const float h = density.spacing();

  SurfaceStats stats;
  auto t0 = std::chrono::steady_clock::now();
  const surface::Identification id =
      surface::identifySurface(density, settings.threshold, settings.liquidIsDense, ws, !featureTransform);
  stats.identifyMs = msSince(t0);
  stats.hasSurface = id.hasSurface;
  stats.pinned = id.pinned;

  t0 = std::chrono::steady_clock::now();
  surface::FillSettings fs;
  fs.maxDistance = std::isfinite(settings.maxDistance) ? settings.maxDistance / h : surface::kFar;
  fs.tolerance = settings.tolerance;
  fs.maxIterations = settings.maxIterations;
  fs.blockSize = settings.blockSize;
  fs.closestPoint = settings.closestPoint;
  if (!featureTransform) stats.iterations = impl_->solver.fill(ws, fs, impl_->strategy(settings.strategy));

  // Unreached points (beyond the band, or no surface at all) get the clamp; unbounded: the grid's diagonal,
  // which no distance inside the grid exceeds.
  const GridShape& g = density.shape();
  const float diagonal = std::sqrt(float(g.nx - 1) * float(g.nx - 1) + float(g.ny - 1) * float(g.ny - 1) +
                                   float(g.nz - 1) * float(g.nz - 1)) +
                         1.0f;
  const float clampCells = std::isfinite(fs.maxDistance) ? fs.maxDistance : diagonal;
  sdf.reshape(density.geometry());
  float* out = sdf.data();
  if (featureTransform) {  // writes the signed, clamped field itself (one pass fewer)
    impl_->featureTransform.fill(ws, fs.maxDistance, clampCells, h, out);
    stats.fillMs = msSince(t0);
    return stats;
  }
  const float* dist = ws.dist.data();
  const float* phi = ws.phi.data();
  parallel::forRange(
      0, g.count(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t p = b; p < e; ++p) {
          const float d = std::min(dist[p], clampCells) * h;
          out[p] = phi[p] > 0.0f ? -d : d;
        }
      },
      1 << 14);
  stats.fillMs = msSince(t0);
  return stats;
}

}  // namespace eddy
