// Fast fill for the surface stage: exact Euclidean feature transform of the pinned points, then the
// tangent-disc distance to the nearest pinned point's surface sample (strategy "feature_transform").
//
// Promise: after identifySurface, `fill` writes the final signed, clamped field (world units, negative
// inside, |value| <= clampCells * h) for every grid point, in one call, with no sweeping iterations:
//  - pinned points: their identified distance, unchanged;
//  - points next to a pinned point (26-neighbourhood): identification's best of its 26 neighbours' samples;
//  - other points: d = sqrt(distance2(sample of the nearest pinned lattice point, x)); within polishRadius
//    cells that sample is compared with the samples of the pinned face neighbours of that lattice point
//    (the nearest pinned lattice point is not always the one whose sample is nearest; far from the surface
//    that mismatch is second order);
//  - points farther than maxDistance (+2 cells of slack) from every pinned point: the clamp, without work.
// The nearest pinned lattice point is exact (squared lattice distance, ties to the first parabola in the
// lower envelope, i.e. a fixed order): separable lower envelopes of parabolas (Felzenszwalb & Huttenlocher
// 2012) along x per row, then y, then z, each line computed by one task in a fixed order, so the result is
// bitwise identical for any thread count. ws.dist and ws.source of free points are left as identification
// wrote them (the field goes straight to `out`).
// Cost: O(N) — 3 line passes over the reached rows (8 bytes read + 8 written per point and pass) and one
// output pass; in a narrow band only rows within reach of a pinned point are read or written (a row flag per
// pass), the rest of the grid costs one store per point. Buffers (8 bytes per point, plus per-thread line
// scratch) grow only, so per-frame use with a fixed grid size allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "sim/surface/surface_workspace.h"

namespace eddy::surface {

class FeatureTransform {
 public:
  // maxDistance: band in cells (kFar = unbounded); clampCells: |value| for unreached points and the cap of
  // every value, in cells; h: the grid spacing (the output is in world units); out: ws.shape.count() floats.
  void fill(const Workspace& ws, float maxDistance, float clampCells, float h, float* out);

  // Points whose nearest pinned point is within this many cells get the polish (see above).
  static constexpr float kPolishRadius = 3.5f;

  struct Scratch {  // one line tile: gathered input, lower envelope, output
    std::vector<float> height;
    std::vector<std::int32_t> feature;
    std::vector<float> outHeight;
    std::vector<std::int32_t> outFeature;
    std::vector<int> rows;       // non-empty input rows of the tile, ascending
    std::vector<int> vertex;     // envelope: line position of each parabola
    std::vector<float> apex;     // envelope: height of each parabola
    std::vector<std::int32_t> owner;  // envelope: feature of each parabola
    std::vector<float> from;     // envelope: left end of each parabola's interval
  };

 private:
  std::vector<float> height_;          // squared lattice distance to `feature_` (after the current pass)
  std::vector<std::int32_t> feature_;  // flat index of the nearest pinned point found so far, -1 none
  std::vector<std::uint8_t> rowX_, rowY_, rowZ_;  // per (j, k) row: holds a reached point after that pass
  tbb::enumerable_thread_specific<Scratch> scratch_;
};

}  // namespace eddy::surface
