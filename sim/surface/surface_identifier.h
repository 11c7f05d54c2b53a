// Surface identification: density grid -> pinned distances at the grid points next to the iso-surface.
//
// Input: a density grid (any shape, >= 1 point per axis), the iso value and which side is inside.
// Output (in the Workspace, lattice units): phi, and for every point with a sign change to a face neighbour
// (edges on every face of the grid included) pinned = 1, dist = its unsigned distance to the locally fitted
// surface plane, source = index of its closest surface point in `sources` (flat index order). Every other
// point gets dist = kFar, source = -1. Deterministic and independent of the thread count. Cost: ~3 passes
// over the grid, parallel over z-slices.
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
// seedDiagonal = false skips pass 4 (seeding the free 26-neighbours of pinned points), which only the
// sweeping fills need; those points then keep dist = kFar, source = none().
Identification identifySurface(const UniformGrid<float>& density, float threshold, bool liquidIsDense,
                               Workspace& ws, bool seedDiagonal = true);

}  // namespace eddy::surface
