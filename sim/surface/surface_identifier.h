// Surface identification: density grid -> pinned distances at the grid points next to the iso-surface.
//
// Input: a density grid (any shape, >= 1 point per axis), the iso value and which side is inside.
// Output (in the Workspace, lattice units): for every point with a sign change to a face neighbour (edges on
// every face of the grid included) pinned = 1, and its surface sample in `sources` (flat index order, the
// sample's `dist` = the point's unsigned distance to the locally fitted surface plane), source = the
// sample's index. Then, by the fill it is for:
//  - forSweeps (the sweeping fills): phi; dist = the pinned distance at pinned points, kFar elsewhere;
//    source = none() at free points, then pass 4 seeds the free 26-neighbours of pinned points;
//  - !forSweeps (the feature transform): `inside` (1 where phi > 0) instead of phi, and nothing else: free
//    points' dist and source, and dist at pinned points, are not written (the fill reads the samples).
// Deterministic and independent of the thread count.
// Cost: one pass over the grid, parallel over z-slices: each x row is classified branch-free 16 points at
// a time (its signs against its x neighbours and the 4 rows beside it, signs taken from the density so no
// slice waits for another), and the sub-cell distance is computed only at the pinned points; then a pass
// over the pinned points only (samples into flat order). ~1.3 ns per point at 128^3 on the 2-core box,
// 1 thread (the 6-blob field; 7 before the rewrite).
//
// The distance estimate: the surface is the plane through the nearest edge crossing (linear interpolation of
// density - threshold) with the normal of the central-difference gradient of the density at the point; where
// the gradient is degenerate it falls back to the plane through the nearest crossing on each axis (d = 1 /
// sqrt(sum 1/d_a^2)). Both are exact for a planar surface; for a sphere of radius R cells the error is about
// 1 / (2R) cells.
#pragma once

#include <cstddef>

#include "engine/uniform_grid.h"
#include "sim/surface/surface_workspace.h"

namespace eddy::surface {

struct Identification {
  bool hasSurface = false;
  std::size_t pinned = 0;
  bool anyInside = false;  // with no surface: whether the whole grid is inside
};

// Throws InputError naming the first (flat order) non-finite density value as (i, j, k).
// forSweeps: see above (true for the sweeping fills, false for the feature transform).
Identification identifySurface(const UniformGrid<float>& density, float threshold, bool liquidIsDense,
                               Workspace& ws, bool forSweeps = true);

}  // namespace eddy::surface
