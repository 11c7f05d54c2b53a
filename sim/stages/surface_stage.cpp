#include "sim/stages/surface_stage.h"

#include <limits>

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
  }
  const SurfaceStats st = surface_.compute(state.density, settings_.surface(), state.sdf);
  profiler.add(profiler.stage("identify"), st.identifyMs);
  profiler.add(profiler.stage("eikonal"), st.fillMs);
  state.stats.surface = st;
  state.stats.gridShape = state.density.shape();
}

}  // namespace eddy
