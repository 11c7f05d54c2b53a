// The surface stage: splat the vortons' density excess onto the uniform grid (fit to the vortons, or a fixed
// box), identify where it crosses surface.threshold, and fill the signed distance field (the chosen
// distance fill). When the buoyancy stage left a buoyant excess per vorton, the same pass also splats it,
// the temperature, the soot and the flame rate onto grids of the density's lattice (else those are empty).
// A liquid beside solids (setSolids): a point near a wall gets only the part of each particle's kernel
// that lies on the fluid side, so the density dips along every wall and the surface would open an air film
// there. Each such point's density is divided by the splat, at that point, of a uniform fill of the
// particles' lattice outside the solids (Shepard's normalization; exact beside a plane wall for a liquid
// filling the fluid side uniformly); a point within two cells inside a solid then takes at least the
// density one cell out from the wall along the normal, so that the liquid meets the wall square and fills
// every cut cell's fluid part; and fluidFraction gets each cell's share outside the solids.
// Parameters: splat.*, grid.*, surface.*.
// Reads: vortons, buoyantExcess. Writes: density, buoyancy, temperature, smoke, flame, sdf, fluidFraction,
// stats.surface, stats.gridShape.
// Profiler rows: splat, identify, eikonal.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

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

  // The solids a liquid meets and the lattice its particles are emitted on.
  struct SolidFill {
    std::function<float(const glm::vec3&)> distance;  // to the nearest solid (m), negative inside
    glm::vec3 min{0.0f}, max{0.0f};                   // the box the particles' lattice fills
    float spacing = 0.0f;                             // the lattice's spacing (m)
  };
  void setSolids(SolidFill fill);  // an empty `distance` removes them

 private:
  void buildWallCorrection(const GridGeometry& g, SimState& state);

  SurfaceStageSettings settings_;
  SolidFill fill_;
  GridGeometry correctedGeometry_{};  // the lattice and kernel the correction below was built for
  float correctedKernel_ = 0.0f;
  std::vector<std::pair<std::size_t, float>> wallCorrection_;  // (point, factor) where the factor is not 1
  // A point just inside a solid takes the density one cell out from the wall along its normal (at least):
  // the liquid goes on into the wall and meets it square, so every cut cell's fluid part is inside it.
  struct Extension {
    std::size_t point;
    std::size_t from[8];
    float weight[8];
  };
  std::vector<Extension> extension_;
  std::vector<float> extended_;
  DensitySplatter splatter_;
  LiquidSurface surface_;
};

}  // namespace eddy
