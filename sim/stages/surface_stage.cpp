#include "sim/stages/surface_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "engine/parallel.h"

namespace eddy {

namespace {
const Choices<bool>& gridModes() {
  static const Choices<bool> table("grid.mode", {{"fit", false}, {"fixed", true}});
  return table;
}
const Choices<bool>& insides() {
  static const Choices<bool> table("surface.inside", {{"dense", true}, {"light", false}});
  return table;
}
}  // namespace

GridFit SurfaceStageSettings::fit() const {
  GridFit f;
  f.spacing = spacing;
  f.paddingCells = padding;
  f.maxPoints = std::size_t(maxPoints);
  return f;
}

SurfaceSettings SurfaceStageSettings::surface() const {
  SurfaceSettings s;
  s.threshold = threshold;
  s.liquidIsDense = liquidIsDense;
  s.maxDistance = maxDistance > 0.0f ? maxDistance : std::numeric_limits<float>::infinity();
  s.tolerance = tolerance;
  s.maxIterations = maxIterations;
  s.strategy = strategy;
  return s;
}

const ParameterBindings<SurfaceStageSettings>& SurfaceStage::bindings() {
  using S = SurfaceStageSettings;
  static const auto b =
      ParameterBindings<S>()
          .real("splat.kernel_scale", &S::kernelScale, 0.5, 8.0, "",
                "Support radius of a vorton's density splat, in multiples of its core radius.")
          .choice("grid.mode", &S::fixedGrid, gridModes(),
                  "fit: the density grid follows the vortons each step; fixed: grid.min to grid.max.")
          .real("grid.spacing", &S::spacing, 1e-4, 10.0, "m",
                "Cell size of the density and signed-distance grids.")
          .integer("grid.padding", &S::padding, 0, 256, "cells",
                   "Empty cells kept around the vortons' splat support (fit mode).")
          .integer("grid.max_points", &S::maxPoints, 8, std::int64_t(1) << 30, "points",
                   "Largest grid allowed (memory guard: each point costs about 16 bytes).")
          .vec3("grid.min", &S::gridMin, -1e4, 1e4, "m", "Lower corner of the fixed grid.")
          .vec3("grid.max", &S::gridMax, -1e4, 1e4, "m", "Upper corner of the fixed grid.")
          .real("surface.threshold", &S::threshold, -1e6, 1e6, "kg/m^3",
                "Density excess on the liquid surface; defaults to half the largest emitted density excess.")
          .choice("surface.inside", &S::liquidIsDense, insides(),
                  "Which side of the threshold is liquid: dense (a drop) or light (a bubble).")
          .real("surface.max_distance", &S::maxDistance, 0.0, 1e6, "m",
                "Clamp of the signed distance field (a narrow band); 0 means unbounded.")
          .real("surface.tolerance", &S::tolerance, 1e-7, 1.0, "cells",
                "Eikonal convergence tolerance, in cell widths.")
          .integer("surface.max_iterations", &S::maxIterations, 1, 100000, "",
                   "Cap on rounds of 8 fast sweeps.")
          .choice("surface.strategy", &S::strategy, LiquidSurface::strategies(),
                  "Distance fill: feature_transform (exact Euclidean, fastest) or a fast-sweeping Eikonal "
                  "schedule.");
  return b;
}

void SurfaceStage::setSolids(SolidFill fill) {
  fill_ = std::move(fill);
  correctedGeometry_ = GridGeometry{};
  correctedKernel_ = 0.0f;
  wallCorrection_.clear();
}

void SurfaceStage::buildWallCorrection(const GridGeometry& g, SimState& state) {
  correctedGeometry_ = g;
  correctedKernel_ = settings_.kernelScale;
  wallCorrection_.clear();
  extension_.clear();
  const float h = g.spacing, s = fill_.spacing, reach = settings_.kernelScale * s;
  const GridShape& n = g.shape;
  // Distance to the solids at every point; the points whose kernel support reaches a solid, or within the
  // particles' exclusion gap of one (the emitters keep particles half a lattice spacing off the solids).
  UniformGrid<float> distance(g);
  parallel::forEach(0, std::size_t(n.nz), [&](std::size_t k) {
    for (int j = 0; j < n.ny; ++j)
      for (int i = 0; i < n.nx; ++i) distance.at(i, j, int(k)) = fill_.distance(g.position(i, j, int(k)));
  });
  const float band = reach + s;
  state.fluidFraction.reset(g, 1.0f);
  for (std::size_t p = 0; p < distance.size(); ++p)
    state.fluidFraction[p] = std::clamp(0.5f + distance[p] / h, 0.0f, 1.0f);
  // The fill: every lattice site outside the solids within reach of such a point, as the emitters place it.
  const glm::ivec3 sites = glm::max(glm::ivec3(glm::round((fill_.max - fill_.min) / s)), glm::ivec3(0));
  std::vector<std::vector<glm::vec3>> planes(std::size_t(sites.z));
  parallel::forEach(0, std::size_t(sites.z), [&](std::size_t k) {
    for (int j = 0; j < sites.y; ++j)
      for (int i = 0; i < sites.x; ++i) {
        const glm::vec3 x = fill_.min + s * glm::vec3(float(i) + 0.5f, float(j) + 0.5f, float(k) + 0.5f);
        const float d = fill_.distance(x);
        if (d >= 0.5f * s && d < band + reach + h) planes[k].push_back(x);
      }
  });
  // The extension: each point within two cells inside a solid reads the density (trilinearly) one cell
  // out from the wall along the distance's gradient.
  for (int k = 0; k < n.nz; ++k)
    for (int j = 0; j < n.ny; ++j)
      for (int i = 0; i < n.nx; ++i) {
        const std::size_t p = g.index(i, j, k);
        const float d = distance[p];
        if (!(d < 0.0f && d > -2.0f * h)) continue;
        const glm::vec3 x = g.position(i, j, k);
        const float e = 0.25f * h;
        glm::vec3 normal;
        for (int a = 0; a < 3; ++a) {
          glm::vec3 step(0.0f);
          step[a] = e;
          normal[a] = fill_.distance(x + step) - fill_.distance(x - step);
        }
        if (!(glm::dot(normal, normal) > 0.0f)) continue;
        const glm::vec3 q = g.toLattice(x + (h - d) * glm::normalize(normal));
        const glm::ivec3 c =
            glm::clamp(glm::ivec3(glm::floor(q)), glm::ivec3(0), glm::ivec3(n.nx - 2, n.ny - 2, n.nz - 2));
        if (n.nx < 2 || n.ny < 2 || n.nz < 2) continue;
        const glm::vec3 f = glm::clamp(q - glm::vec3(c), glm::vec3(0.0f), glm::vec3(1.0f));
        Extension x8{p, {}, {}};
        for (int corner = 0; corner < 8; ++corner) {
          const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
          x8.from[corner] = g.index(c.x + di, c.y + dj, c.z + dk);
          x8.weight[corner] = (di ? f.x : 1.0f - f.x) * (dj ? f.y : 1.0f - f.y) * (dk ? f.z : 1.0f - f.z);
        }
        extension_.push_back(x8);
      }
  Vortons fill;
  for (const auto& plane : planes)
    for (const glm::vec3& x : plane) fill.add(x, glm::vec3(0.0f), s, s * s * s, 1.0f);
  if (fill.empty()) return;
  UniformGrid<float> share(g);
  DensitySplatter().splat(fill, settings_.kernelScale, share);
  // The factor is capped where a point inside a solid sees only a sliver of the fill: the liquid then
  // reaches a little way into the wall (hidden by it) instead of amplifying the particles' noise there.
  constexpr float kMinShare = 0.2f;
  for (std::size_t p = 0; p < share.size(); ++p) {
    if (!(std::abs(distance[p]) < band)) continue;
    const float factor = 1.0f / std::max(share[p], kMinShare);
    if (std::abs(factor - 1.0f) > 1e-5f) wallCorrection_.emplace_back(p, factor);
  }
}

void SurfaceStage::run(SimState& state, StepContext& context) {
  Profiler& profiler = context.profiler;
  {
    auto scope = profiler.scope("splat");
    const GridGeometry g = settings_.fixedGrid
                               ? fixedGrid(settings_.gridMin, settings_.gridMax, settings_.fit())
                               : fitGrid(state.vortons, settings_.kernelScale, settings_.fit());
    if (!(state.density.geometry() == g)) state.density.reshape(g);
    const Vortons& v = state.vortons;
    if (state.buoyantExcess.size() == v.size() && !v.empty()) {
      // The buoyancy stage found heat or soot: the volume fields come from the same pass as the density.
      const SplatField fields[] = {{v.densityExcess.data(), nullptr, &state.density},
                                   {state.buoyantExcess.data(), nullptr, &state.buoyancy},
                                   {nullptr, v.temperature.data(), &state.temperature},
                                   {nullptr, v.smoke.data(), &state.smoke},
                                   {v.flame.data(), nullptr, &state.flame}};
      splatter_.splat(v, settings_.kernelScale, fields);
    } else {
      splatter_.splat(v, settings_.kernelScale, state.density);
      for (UniformGrid<float>* grid : {&state.buoyancy, &state.temperature, &state.smoke, &state.flame})
        if (!grid->empty()) *grid = UniformGrid<float>();
    }
    if (fill_.distance) {
      if (!(correctedGeometry_ == g) || correctedKernel_ != settings_.kernelScale ||
          !(state.fluidFraction.geometry() == g))
        buildWallCorrection(g, state);
      for (const auto& [p, factor] : wallCorrection_) state.density[p] *= factor;
      // Read every extension's source before writing any (a source may itself be extended).
      extended_.resize(extension_.size());
      for (std::size_t e = 0; e < extension_.size(); ++e) {
        float value = 0.0f;
        for (int c = 0; c < 8; ++c) value += extension_[e].weight[c] * state.density[extension_[e].from[c]];
        extended_[e] = value;
      }
      for (std::size_t e = 0; e < extension_.size(); ++e) {
        float& d = state.density[extension_[e].point];
        d = std::max(d, extended_[e]);
      }
    } else if (!state.fluidFraction.empty()) {
      state.fluidFraction = UniformGrid<float>();
    }
  }
  const SurfaceStats st = surface_.compute(state.density, settings_.surface(), state.sdf);
  profiler.add(profiler.stage("identify"), st.identifyMs);
  profiler.add(profiler.stage("eikonal"), st.fillMs);
  state.stats.surface = st;
  state.stats.gridShape = state.density.shape();
}

}  // namespace eddy
