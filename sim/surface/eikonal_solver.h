// Eikonal fill: fast sweeping from the pinned points over the rest of the grid (lattice units, |grad u| = 1).
//
// Input: a Workspace after identifySurface. Output: ws.dist holds, for every point within `maxDistance` cells
// of the surface, its unsigned distance (points farther stay kFar); pinned points never change. Two updates:
//  - closest point (default): each point carries the index of a surface point; a sweep gives it the nearest
//  of
//    its 6 face neighbours' surface points, measured with the true Euclidean distance (error ~0.01 cell, no
//    first-order growth far from the surface);
//  - Godunov: the first-order upwind update (1-, 2- and 3-neighbour cases) on the distances alone.
// Sweeps cycle through all 8 orderings; the fill stops once 8 consecutive sweeps changed nothing by more than
// `tolerance` cells, or after maxIterations rounds of 8. Blocks outside the band, and blocks none of whose
// points or face neighbours changed in the last 8 sweeps, are skipped (both decisions depend on data only).
// The result is bitwise independent of the strategy and thread count (see sweep_strategies.h).
// Cost: one pass over a processed block's points per sweep; the 6-blob field at 128^3 needs ~20 full-grid
// sweep equivalents (closest point) at ~30 ns per point update (3 tangent-disc distances, scalar).
#pragma once

#include <cstdint>
#include <vector>

#include "sim/surface/surface_workspace.h"
#include "sim/surface/sweep_strategies.h"

namespace eddy::surface {

struct FillSettings {
  float maxDistance = kFar;  // cells; kFar = unbounded
  float tolerance = 1e-4f;   // cells
  int maxIterations = 64;    // rounds of 8 sweeps
  int blockSize = 16;
  bool closestPoint = true;
};

class EikonalSolver {
 public:
  // Returns the number of rounds of 8 sweeps started (0 when there is nothing to fill).
  int fill(Workspace& ws, const FillSettings& settings, SweepStrategy& strategy);

 private:
  void markBand(const Workspace& ws, float maxDistance);

  BlockLayout layout_;
  std::vector<int> lastChanged_;  // per block: the last sweep in which a value changed by more than tolerance
  std::vector<std::uint8_t> band_;  // per block: may hold points within maxDistance of the surface
  std::vector<std::uint8_t> scratch_;
};

}  // namespace eddy::surface
