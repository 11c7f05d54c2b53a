// The surface stage: splat the vortons' density excess onto the uniform grid (fit to the vortons, or a fixed
// box), identify where it crosses surface.threshold, and fill the signed distance field (the chosen
// distance fill). When the buoyancy stage left a buoyant excess per vorton, the same pass also splats it,
// the temperature, the soot and the flame rate onto grids of the density's lattice (else those are empty).
// Parameters: splat.*, grid.*, surface.*.
// Reads: vortons, buoyantExcess. Writes: density, buoyancy, temperature, smoke, flame, sdf, stats.surface,
// stats.gridShape.
// Profiler rows: splat, identify, eikonal.
#pragma once

#include <cstdint>
#include <string>

#include <glm/vec3.hpp>

#include "engine/parameter_bindings.h"
#include "sim/density_splat.h"
#include "sim/stage.h"
#include "sim/surface/liquid_surface.h"

namespace eddy {

struct SurfaceStageSettings {
  float kernelScale = 2.0f;  // splat support radius in core radii
  bool fixedGrid = false;
  float spacing = 0.02f;  // m
  int padding = 4;        // cells
  std::int64_t maxPoints = 32 << 20;
  glm::vec3 gridMin{-1.0f}, gridMax{1.0f};
  float threshold = 0.5f;  // kg/m^3; the scene's default is half its largest emitted density excess
  bool liquidIsDense = true;
  float maxDistance = 0.0f;  // m; 0 = unbounded
  float tolerance = 1e-4f;   // cells
  int maxIterations = 64;
  std::string strategy = SurfaceSettings{}.strategy;

  GridFit fit() const;
  SurfaceSettings surface() const;
};

class SurfaceStage final : public Stage {
 public:
  static const ParameterBindings<SurfaceStageSettings>& bindings();
  const char* name() const override { return "surface"; }
  void configure(const ParameterSet& p) override { settings_ = bindings().read(p); }
  void run(SimState& state, StepContext& context) override;
  const SurfaceStageSettings& settings() const { return settings_; }

 private:
  SurfaceStageSettings settings_;
  DensitySplatter splatter_;
  LiquidSurface surface_;
};

}  // namespace eddy
