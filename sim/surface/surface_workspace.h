// Buffers shared by surface identification and the Eikonal fill, owned by one LiquidSurface and reused across
// frames: `prepare` reallocates only when the point count grows, so an unchanged grid size allocates nothing.
//
// All distances in here are in lattice units (one cell = 1); LiquidSurface scales by the spacing at the end.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"

namespace eddy::surface {

inline constexpr float kFar = std::numeric_limits<float>::infinity();  // "not reached yet"

// A sample of the surface: a point on it, its unit normal, and how far (cells) along the tangent plane the
// sample stands for its neighbourhood. Samples are about a cell apart (up to sqrt(2) on diagonal surfaces),
// so measuring to the tangent disc of radius ~0.75 instead of to the point removes the "nearest sample is not
// the nearest surface point" error (up to 0.4 cells) at the cost of r^2 / (2 R) cells on a surface of radius
// R.
struct SurfacePoint {
  glm::vec3 p{0.0f};
  float radius = 0.0f;  // 0: no reliable normal, plain distance to p
  glm::vec3 n{0.0f};
  float dist = 0.0f;  // the identified distance of the pinned point this sample belongs to
};

// Squared distance (cells^2) from lattice point x to the sample's tangent disc.
inline float distance2(const SurfacePoint& s, const glm::vec3& x) {
  const glm::vec3 v = x - s.p;
  const float vv = v.x * v.x + v.y * v.y + v.z * v.z;
  const float dn = v.x * s.n.x + v.y * s.n.y + v.z * s.n.z;
  // Branch-free (the sweeps call this for unpredictable candidates): tangential overshoot beyond the disc.
  const float excess = std::max(0.0f, std::sqrt(std::max(0.0f, vv - dn * dn)) - s.radius);
  return dn * dn + excess * excess;
}

struct Workspace {
  GridShape shape;
  // +: inside the liquid, -/0: outside (density - threshold, sign-flipped for bubbles). Written only when
  // identifying for the sweeps (the feature transform needs only the sign: `inside`).
  std::vector<float> phi;
  std::vector<std::uint8_t>
      inside;  // 1 where phi > 0; written only when identifying for the feature transform
  // unsigned distance to the surface, kFar where unknown (the sweeps' field; not written for the feature
  // transform, which takes the pinned distances from SurfacePoint::dist)
  std::vector<float> dist;
  // index into `sources` of the point's closest surface point, none() = none (for the feature transform:
  // written at pinned points only)
  std::vector<std::int32_t> source;
  std::vector<std::uint8_t> pinned;  // 1: set by identification, never changed by the fill
  std::vector<SurfacePoint>
      sources;                  // surface samples of the pinned points (lattice coordinates), flat order,
                                // then one sentinel far outside the grid (so lookups need no branch)
  std::size_t sourceCount = 0;  // samples before the sentinel
  std::int32_t none() const { return std::int32_t(sourceCount); }
  std::vector<std::uint8_t> rowPinned;  // per (j, k) row: 1 if it holds a pinned point
  std::vector<std::size_t> sliceCount;  // per z-slice: index of its first sample in `sources`; then the total
  // Identification's per-slice staging (capacity kept across frames): samples and flat indices of the
  // slice's pinned points in flat order, and the slice's first non-finite density (or SIZE_MAX).
  std::vector<std::vector<SurfacePoint>> sliceSamples;
  std::vector<std::vector<std::uint32_t>> slicePoints;
  std::vector<std::size_t> sliceBad;
  std::vector<std::vector<std::uint8_t>> sliceRow;  // the slice's row of inside flags (with padding)

  // Sizes phi (sweeps) or inside (feature transform) for the current shape; the other is left as it is.
  void prepareFor(bool sweeps) {
    if (sweeps)
      phi.resize(shape.count());
    else
      inside.resize(shape.count());
  }

  void prepare(const GridShape& s) {
    shape = s;
    const std::size_t n = s.count();
    dist.resize(n);
    source.resize(n);
    pinned.resize(n);
    rowPinned.resize(std::size_t(s.ny) * std::size_t(s.nz));
    sliceCount.resize(std::size_t(s.nz) + 1);
    sliceSamples.resize(std::size_t(s.nz));
    slicePoints.resize(std::size_t(s.nz));
    sliceBad.resize(std::size_t(s.nz));
    sliceRow.resize(std::size_t(s.nz));
  }
};

}  // namespace eddy::surface
