// Fast fill for the surface stage: exact Euclidean feature transform of the pinned points, then the
// tangent-disc distance to the nearest pinned point's surface sample (strategy "feature_transform").
//
// Promise: after identifySurface (called with forSweeps = false: this fill reads the pinned flags, `inside`,
// the pinned points' `source` and the samples, nothing else), `fill` writes the final signed, clamped field
// (world units, negative inside, |value| <= clampCells * h) for every grid point, in one call, with no
// sweeping iterations:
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
// bitwise identical for any thread count. In a band whose reach is at most maxWindow cells the y and z
// passes take the minimum over the window of positions that can reach the band instead (the same values,
// ties to the lower position as the envelope's; tested bitwise).
// Accuracy (tests/surface, 64^3 and 96^3 analytic shapes): within 3 h max <= 0.21 h, mean <= 0.016 h; whole
// grid mean <= 0.031 h. Cost: O(N), no iterations — the x pass (straight fills between consecutive pinned
// points of a row), the y and z passes (gathering up to 128 x columns at a time, so every strided access is
// a contiguous run of up to 512 bytes, kept at a 576-byte row pitch so column walks use every L1 set; the
// envelopes of 4 columns are built in lockstep, one branch-free push or pop per column and step, their
// interval ends turned into integer start positions once and the owner of each position found by a prefix
// maximum; the band's window minimum is branch-free over 4 columns), and one output pass (tangent-disc
// distances 4 points at a time, the polish only for directions whose features differ). On the 2-core box, 1
// thread, 6-blob field: ~12 ns per point (fill) at 128^3 unbounded, ~3.2 ns in a 4-cell band at 256^3;
// docs/benchmarks-surface.md has the phase split. With a finite band, only segments of 32 x-columns of a row
// within reach of a pinned point (a flag per segment and pass, dilated one cell beyond the reach so every
// face neighbour of a reached point is written) are read or written; the others cost one store per point (the
// clamp). Buffers (8 bytes per point, segment flags, per-thread line scratch) grow only, so per-frame use at
// a fixed grid size allocates nothing.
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
  // accuracy bound (<= 0.5 h within 5 h of the surface) broken on the rounded box at 64^3 (0.59 h); 4.5 and
  // up reach 0.17 h.
  static constexpr float kPolishRadius = 5.0f;

  // Bands whose reach (maxDistance + 2 cells) is at most this many cells take the y and z minima over a
  // window of positions instead of the envelope: the same values (bitwise; tested with 0 = never), cheaper
  // while the window is short (13 positions for a 4-cell band).
  int maxWindow = 12;

  struct Phases {  // wall ms of the last fill's passes (a stage timer for benchmarks)
    double x = 0, y = 0, z = 0, output = 0;
  };
  Phases phases;

  struct Parabola {   // one parabola of a lower envelope
    double lifted;    // f(q) + q^2
    double num, den;  // left end of its interval, num / den (den > 0; the first: -1 / 0)
    int q;            // line position
    std::int32_t f;   // its feature
  };
  struct Scratch {  // one line tile: gathered input, lower envelope, output
    std::vector<float> height;
    std::vector<std::int32_t> feature;
    std::vector<float> outHeight;
    std::vector<std::int32_t> outFeature;
    std::vector<int> rows;        // non-empty input rows of the tile, ascending
    std::vector<Parabola> stack;  // envelopes of kLanes columns, n + 1 each
    std::vector<Parabola> cand;   // their input parabolas, compacted
    std::vector<int> start;       // envelope: first line position each parabola owns
    std::vector<int> owner;       // envelope: parabola owning each line position
    std::vector<int> slots;       // gathered rows of one segment
    std::vector<int> slotAt;      // window pass: gathered row of each line position, -1 none
    std::vector<float> rowD2;     // output: squared distance per point of one row
  };

 private:
  std::vector<float> height_;          // squared lattice distance to `feature_` (after the current pass)
  std::vector<std::int32_t> feature_;  // sample (ws.sources index) of the nearest pinned point so far;
                                       // ws.none() (the far sentinel) where none is within reach
  // per segment of 32 x-columns of a (j, k) row ((j + ny k) * segments + s): may hold a point within reach
  // after that pass (a superset, dilated by one cell); clear segments are neither read nor written
  std::vector<std::uint8_t> segX_, segY_, segZ_;
  tbb::enumerable_thread_specific<Scratch> scratch_;
};

}  // namespace eddy::surface
