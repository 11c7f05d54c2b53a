// Uniform-cell neighbour structure over a point set, rebuilt each step by a parallel counting sort.
//
// Inputs: positions x (m), a cubic cell edge h (m) and optionally the lattice origin o (cells are
// [o + k h, o + (k+1) h), k integer; default o = the points' bounding-box minimum).
// Outputs: order() (sorted slot -> point index, grouped by cell, ascending index within a cell), the points'
// positions in that order, and visitors over all points within a cutoff of any query point.
// Storage: a dense cell box when it has at most maxDenseCells cells (default 8 N + 4096), else a hash table
// of 2^k >= 2 N buckets whose entries are checked against the cell's integer coordinates — so far-apart
// points cost O(N) memory, never O(extent^3). No per-cell vectors: cellStart (prefix sums) + order only.
// Cost: build O(N + cells) time, parallel; a neighbour visit costs O(min((2r+1)^3, N) + candidates), r =
// ceil(cutoff / h) (a hashed list scans all points in slot order when that is cheaper). Buffers are reused
// between builds. Deterministic: the sorted order and every visit order (cells in ascending z, y, x offset,
// ascending index within a cell) do not depend on the thread count. Build with cellSize = cellSizeFor(cutoff)
// so a cutoff query visits only the 27 nearest cells.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace eddy {

class CellList {
 public:
  // Rebuilds over x. Throws InputError for a non-positive cell size or a spread beyond 2^30 cells per axis,
  // NonFiniteError for a non-finite position. Empty x gives an empty list.
  void build(std::span<const glm::vec3> x, float cellSize);
  void build(std::span<const glm::vec3> x, float cellSize, const glm::vec3& origin);

  // A cell edge just above cutoff / cellsPerCutoff: rounding in the cell assignment can never push a pair
  // within the cutoff further apart, so cutoff queries visit (2 cellsPerCutoff + 1)^3 cells (minus the
  // culled corners). 1 suits ~30 points per cell or fewer; 2 cuts the candidates when cells hold more.
  static float cellSizeFor(float cutoff, int cellsPerCutoff = 1) {
    return cutoff * 1.0001f / float(cellsPerCutoff);
  }

  // 0 = automatic (8 N + 4096); tests lower it to force the hashed layout.
  void setMaxDenseCells(std::size_t cells) { maxDenseCells_ = cells; }

  std::size_t size() const { return order_.size(); }
  bool empty() const { return order_.empty(); }
  float cellSize() const { return float(h_); }
  bool hashed() const { return hashed_; }
  std::span<const std::uint32_t> order() const { return order_; }
  std::span<const glm::vec3> sortedPositions() const { return sortedPos_; }
  // Dense layout only: the box of cells [boxLo, boxLo + boxDims).
  glm::ivec3 boxLo() const { return lo_; }
  glm::ivec3 boxDims() const { return dims_; }

  // Continuous lattice coordinate (p - o) / h, in double so floor() is the cell index for any extent.
  glm::dvec3 lattice(const glm::vec3& p) const {
    return {(double(p.x) - ox_) * invH_, (double(p.y) - oy_) * invH_, (double(p.z) - oz_) * invH_};
  }
  glm::ivec3 cellOf(const glm::vec3& p) const { return cellOfLattice(lattice(p)); }
  static glm::ivec3 cellOfLattice(const glm::dvec3& u) {
    return {clampCell(u.x), clampCell(u.y), clampCell(u.z)};
  }

  // f(slot) for every point in cell c, ascending point index.
  template <typename F>
  void forEachInCell(const glm::ivec3& c, F&& f) const {
    if (order_.empty()) return;
    if (!hashed_) {
      const glm::ivec3 d = c - lo_;
      if (d.x < 0 || d.y < 0 || d.z < 0 || d.x >= dims_.x || d.y >= dims_.y || d.z >= dims_.z) return;
      const std::size_t b = denseIndex(d);
      for (std::uint32_t s = cellStart_[b]; s < cellStart_[b + 1]; ++s) f(s);
    } else {
      const std::size_t b = hashIndex(c);
      for (std::uint32_t s = cellStart_[b]; s < cellStart_[b + 1]; ++s)
        if (sortedCell_[s] == c) f(s);
    }
  }

  // f(slot) for every point in cells (x0..x1, y, z), in the order forEachInCell visits them cell by cell
  // (dense layout: one contiguous run of slots).
  template <typename F>
  void forEachInRow(int x0, int x1, int y, int z, F&& f) const {
    if (order_.empty()) return;
    if (hashed_) {
      for (int x = x0; x <= x1; ++x) forEachInCell(glm::ivec3(x, y, z), f);
      return;
    }
    const int dy = y - lo_.y, dz = z - lo_.z;
    x0 = std::max(x0, lo_.x);
    x1 = std::min(x1, lo_.x + dims_.x - 1);
    if (dy < 0 || dz < 0 || dy >= dims_.y || dz >= dims_.z || x0 > x1) return;
    const std::size_t row = denseIndex(glm::ivec3(0, dy, dz));
    const std::uint32_t s1 = cellStart_[row + std::size_t(x1 - lo_.x) + 1];
    for (std::uint32_t s = cellStart_[row + std::size_t(x0 - lo_.x)]; s < s1; ++s) f(s);
  }

  // f(s0, s1) for runs of slots [s0, s1) that together hold every point within cutoff of p (and others
  // near it), in the fixed visit order. Dense layout: one run per row of cells. Hashed layout: the points
  // of each cell are not contiguous, so use forEachNeighborSlot.
  template <typename F>
  void forEachCandidateRun(const glm::vec3& p, float cutoff, F&& f) const {
    forEachRow(p, cutoff, [&](int x0, int x1, int y, int z) {
      const std::size_t row = denseIndex(glm::ivec3(0, y - lo_.y, z - lo_.z));
      f(cellStart_[row + std::size_t(x0 - lo_.x)], cellStart_[row + std::size_t(x1 - lo_.x) + 1]);
    });
  }

  // f(slot, r2) for every point within cutoff of p (r2 = |p - x|^2 <= cutoff^2, computed as dot(p - x, p - x)
  // in float). p itself is visited if it is one of the points.
  template <typename F>
  void forEachNeighborSlot(const glm::vec3& p, float cutoff, F&& f) const {
    if (order_.empty() || !(cutoff >= 0.0f)) return;
    const float c2 = cutoff * cutoff;
    auto visit = [&](std::uint32_t s) {
      const glm::vec3 d = p - sortedPos_[s];
      const float r2 = glm::dot(d, d);
      if (r2 <= c2) f(s, r2);
    };
    if (hashed_ && scanAll(cutoff)) {
      // A cutoff spanning more cells than there are points: scanning the points is cheaper.
      for (std::uint32_t s = 0; s < sortedPos_.size(); ++s) visit(s);
      return;
    }
    forEachRow(p, cutoff, [&](int x0, int x1, int y, int z) { forEachInRow(x0, x1, y, z, visit); });
  }

  // f(j, r2) with j the point's index in the built x.
  template <typename F>
  void forEachNeighbor(const glm::vec3& p, float cutoff, F&& f) const {
    forEachNeighborSlot(p, cutoff, [&](std::uint32_t s, float r2) { f(order_[s], r2); });
  }

 private:
  // In cell units, with a margin for float r2 and the cell assignment's rounding; cellSizeFor() keeps the
  // stencil radius at cellsPerCutoff.
  double reachOf(float cutoff) const { return std::min(double(cutoff) * invH_ * (1.0 + 1e-6), 5e8); }
  bool scanAll(float cutoff) const {
    const double r = std::max(1.0, std::ceil(reachOf(cutoff)));
    return std::pow(2.0 * r + 1.0, 3.0) > double(sortedPos_.size() + 64);
  }
  // row(x0, x1, y, z) for each row of cells within reach of p, clipped to the dense box and with cells
  // whose box lies beyond the cutoff trimmed (matters for cells smaller than the cutoff); z, y ascending.
  template <typename Row>
  void forEachRow(const glm::vec3& p, float cutoff, Row&& row) const {
    if (order_.empty() || !(cutoff >= 0.0f)) return;
    const double reach = reachOf(cutoff), reach2 = reach * reach;
    const int r = std::max(1, int(std::ceil(reach)));
    const glm::dvec3 u = lattice(p);
    const glm::ivec3 c = cellOfLattice(u);
    glm::ivec3 a = c - r, b = c + r;
    if (!hashed_) {
      a = glm::max(a, lo_);
      b = glm::min(b, lo_ + dims_ - 1);
    }
    auto gap2 = [](double q, int k) {
      const double g = q < k ? k - q : (q > k + 1 ? q - (k + 1) : 0.0);
      return g * g;
    };
    for (int z = a.z; z <= b.z; ++z) {
      const double gz = gap2(u.z, z);
      if (gz > reach2) continue;
      for (int y = a.y; y <= b.y; ++y) {
        const double gy = gz + gap2(u.y, y);
        if (gy > reach2) continue;
        int x0 = a.x, x1 = b.x;
        while (x0 <= x1 && gy + gap2(u.x, x0) > reach2) ++x0;
        while (x1 >= x0 && gy + gap2(u.x, x1) > reach2) --x1;
        if (x0 <= x1) row(x0, x1, y, z);
      }
    }
  }

  static constexpr double kMaxCell = 1073741824.0;  // 2^30: keeps c +- r and packed hashes in range
  static int clampCell(double u) {
    const double f = std::floor(u);
    return int(f < -kMaxCell ? -kMaxCell : (f > kMaxCell ? kMaxCell : f));
  }
  std::size_t denseIndex(const glm::ivec3& d) const {
    return std::size_t(d.x) +
           std::size_t(dims_.x) * (std::size_t(d.y) + std::size_t(dims_.y) * std::size_t(d.z));
  }
  std::size_t hashIndex(const glm::ivec3& c) const {
    std::uint64_t k = std::uint64_t(std::uint32_t(c.x)) * 0x9E3779B97F4A7C15ull;
    k ^= std::uint64_t(std::uint32_t(c.y)) * 0xC2B2AE3D27D4EB4Full;
    k ^= std::uint64_t(std::uint32_t(c.z)) * 0x165667B19E3779F9ull;
    k ^= k >> 29;
    return std::size_t(k & hashMask_);
  }

  double h_ = 1.0, invH_ = 1.0, ox_ = 0.0, oy_ = 0.0, oz_ = 0.0;
  bool hashed_ = false;
  std::size_t maxDenseCells_ = 0;
  std::uint64_t hashMask_ = 0;
  glm::ivec3 lo_{0}, dims_{0};
  std::vector<glm::ivec3> cell_;          // per point
  std::vector<std::uint32_t> bucket_;     // per point
  std::vector<std::uint32_t> cellStart_;  // per bucket + 1: prefix sums of counts
  std::vector<std::uint32_t> cursor_;
  std::vector<std::uint32_t> order_;    // per slot
  std::vector<glm::vec3> sortedPos_;    // per slot
  std::vector<glm::ivec3> sortedCell_;  // per slot, hashed layout only
};

}  // namespace eddy
