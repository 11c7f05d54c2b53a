// Vorton density excess -> DensityGrid. Each vorton spreads its mass (densityExcess * volume) over grid
// points with a tensor-product cubic B-spline of support radius kernelScale * radius (2 x the core radius by
// default, which is the partition of unity for vortons on a lattice of spacing = radius, so a uniformly
// filled ball splats to a flat interior). Weights are normalized per vorton over the points that lie inside
// the grid, so the total mass on the grid equals the vortons' total mass exactly (to float round-off), even
// for a fixed grid that clips a vorton's support; vortons outside a fixed grid are clamped onto its boundary.
//
// Deterministic and parallel: points are owned by z-planes; each plane gathers the vortons whose support
// reaches it, in ascending vorton order, so every point's sum has the same order at any thread count.
#pragma once

#include <cstdint>
#include <span>

#include "engine/uniform_grid.h"
#include "sim/vortons.h"

namespace eddy {

struct GridFit {
  float spacing = 0.02f;              // m
  int paddingCells = 4;               // empty cells kept beyond the splat support on every side
  std::size_t maxPoints = 64u << 20;  // refuse grids larger than this (memory guard)
  int multiple = 8;  // round each dimension up to a multiple of this (stable sizes, block-friendly)
};

// Geometry of a grid that holds every vorton's splat support plus padding. Throws InputError naming
// grid.max_points (with grid.spacing and grid.max_points as its parameters()) when the grid would exceed
// maxPoints or half the machine's memory, and NonFiniteError when a position is not finite. Sizes are
// computed in doubles, so no product wraps.
GridGeometry fitGrid(const Vortons& v, float kernelScale, const GridFit& fit);
// The fixed grid from min to max (grid.mode = fixed), checked the same way.
GridGeometry fixedGrid(glm::vec3 min, glm::vec3 max, const GridFit& fit);

// One per-vorton field to splat (exactly one of f32, f64 set, indexed like the vortons) and its grid.
struct SplatField {
  const float* f32 = nullptr;
  const double* f64 = nullptr;
  UniformGrid<float>* grid = nullptr;
};

class DensitySplatter {
 public:
  // Overwrites `grid` (keeping its geometry) with the splatted density excess, kg/m^3.
  void splat(const Vortons& v, float kernelScale, UniformGrid<float>& grid);
  // Several fields in one pass over the vortons (the kernel weights are computed once per vorton and
  // plane): every grid takes the first one's geometry and gets its field's content, as above.
  void splat(const Vortons& v, float kernelScale, std::span<const SplatField> fields);

 private:
  std::vector<std::uint32_t> order_, planeStart_;
  std::vector<int> kLo_, kHi_;
  std::vector<float> norm_;
};

}  // namespace eddy
