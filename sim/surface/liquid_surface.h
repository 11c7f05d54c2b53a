// Density grid -> signed distance field of the liquid surface (the per-frame "identify + eikonal" stages).
//
// Contract: `compute` reshapes `sdf` to the density's geometry and fills every point with a finite signed
// distance (negative inside the liquid), clamped to [-maxDistance, maxDistance]. Buffers are owned by the
// LiquidSurface and reused across calls, so a per-frame call with an unchanged grid size allocates nothing.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "engine/uniform_grid.h"

namespace eddy {

struct SurfaceSettings {
  float threshold = 0.5f;     // density value on the surface
  bool liquidIsDense = true;  // true: inside where density > threshold; false (a bubble): where it is below
  float maxDistance =
      std::numeric_limits<float>::infinity();  // |sdf| clamp in world units; infinity = unbounded
  float tolerance = 1e-4f;  // sweeping stops when no value changes by more than tolerance * spacing
  int maxIterations = 64;   // cap on rounds of 8 sweeps
  // Name of the fill, see LiquidSurface::strategies(): "feature_transform" (default: an exact Euclidean
  // feature transform, non-iterative, feature_transform.h, which ignores tolerance, maxIterations, blockSize
  // and closestPoint) or a fast-sweeping schedule ("wavefront", "hyperplane", "serial"), the Eikonal
  // reference.
  std::string strategy = "feature_transform";
  // Fast-sweeping fills only:
  int blockSize = 16;        // edge, in points, of the cubic blocks the fill schedules (2..256); values agree
                             // across block sizes to within the tolerance
  bool closestPoint = true;  // true: carry each point's closest surface point (Euclidean, ~0.01 h); false:
                             // plain first-order Godunov update (the peers' ~0.3 h)
};

struct SurfaceStats {
  bool hasSurface = false;  // false: no crossing found; the field is +maxDistance (or -) everywhere
  std::size_t pinned = 0;   // grid points given a distance by identification
  int iterations = 0;       // rounds of 8 sweeps the fill ran
  double identifyMs = 0.0;
  double fillMs = 0.0;
};

class LiquidSurface {
 public:
  LiquidSurface();
  ~LiquidSurface();
  LiquidSurface(LiquidSurface&&) noexcept;
  LiquidSurface& operator=(LiquidSurface&&) noexcept;

  // Throws InputError if the density holds a NaN/inf (naming the first bad (i, j, k)), if the settings are
  // out of range, or if the strategy name is unknown (listing the known ones).
  SurfaceStats compute(const UniformGrid<float>& density, const SurfaceSettings& settings,
                       UniformGrid<float>& sdf);

  static std::vector<std::string> strategies();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace eddy
