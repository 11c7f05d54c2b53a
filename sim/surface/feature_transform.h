// Fast fill for the surface stage: exact Euclidean feature transform of the pinned points, then the
// tangent-disc distance to the nearest pinned point's surface sample (strategy "feature_transform").
//
// Promise: after identifySurface (called with seedDiagonal = false: this fill does not need pass 4), `fill`
// writes the final signed, clamped field (world units, negative inside, |value| <= clampCells * h) for every
// grid point, in one call, with no sweeping iterations:
//  - pinned points: their identified distance, unchanged (bitwise the value the sweeping fills give them);
//  - other points: d = sqrt(min distance2(sample, x)) over the sample of the nearest pinned lattice point
//    and, within kPolishRadius cells of it, the samples of the nearest pinned points of the 6 face
//    neighbours (the nearest pinned lattice point is not always the one whose sample is nearest, e.g. across
//    rounded edges; one read-only closest-point exchange fixes it, and far away the mismatch is second
//    order);
//  - points farther than maxDistance + 2 cells from every pinned point: the clamp, without further work.
// The nearest pinned lattice point is exact (squared lattice distance; ties to the first parabola of the
// lower envelope, a fixed order): separable lower envelopes of parabolas (Felzenszwalb & Huttenlocher 2012)
// along x per row, then y, then z, each line computed by one task in a fixed order, so the result is
// bitwise identical for any thread count. ws.dist and ws.source of free points are left as identification
// wrote them (the field goes straight to `out`).
// Accuracy (tests/surface, 64^3 and 96^3 analytic shapes): within 3 h max <= 0.21 h, mean <= 0.016 h; whole
// grid mean <= 0.031 h. Cost: O(N), no iterations — 3 line passes (the y and z passes gather up to 128 x
// columns at a time, so every strided access is a contiguous run of up to 512 bytes) and one output pass
// (one or a few tangent-disc distances per point); ~25 ns per point at 128^3 on the shared 2-core box,
// against ~600 for the sweeps. With a finite band, only rows within reach of a pinned point are read or
// written (a flag per row and pass); the others cost one store per point. Buffers (8 bytes per point, row
// flags, per-thread line scratch) grow only, so per-frame use at a fixed grid size allocates nothing.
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

  // Points whose nearest pinned point is within this many cells get the polish (see above). 3.5 left the
  // issue-2 bound (<= 0.5 h within 5 h) broken on the rounded box at 64^3 (0.59 h); 4.5 and up reach 0.17 h.
  static constexpr float kPolishRadius = 5.0f;

  struct Scratch {  // one line tile: gathered input, lower envelope, output
    std::vector<float> height;
    std::vector<std::int32_t> feature;
    std::vector<float> outHeight;
    std::vector<std::int32_t> outFeature;
    std::vector<int> rows;               // non-empty input rows of the tile, ascending
    std::vector<int> vertex;             // envelope: line position of each parabola
    std::vector<float> apex;             // envelope: height of each parabola
    std::vector<std::int32_t> owner;     // envelope: feature of each parabola
    std::vector<double> cutNum, cutDen;  // envelope: left end of each parabola's interval, as a fraction
  };

 private:
  std::vector<float> height_;          // squared lattice distance to `feature_` (after the current pass)
  std::vector<std::int32_t> feature_;  // flat index of the nearest pinned point found so far, -1 none
  std::vector<std::uint8_t> rowX_, rowY_, rowZ_;  // per (j, k) row: holds a reached point after that pass
  tbb::enumerable_thread_specific<Scratch> scratch_;
};

}  // namespace eddy::surface
