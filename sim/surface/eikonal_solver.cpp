#include "sim/surface/eikonal_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace eddy::surface {
namespace {

constexpr int kNever = std::numeric_limits<int>::min() / 2;

struct Span {
  int begin, end, step;  // begin inclusive, end exclusive, in sweep order
};
inline Span span(int b, int size, int n, int s) {
  const int lo = b * size, hi = std::min(n, lo + size);
  return s > 0 ? Span{lo, hi, 1} : Span{hi - 1, lo - 1, -1};
}

// First-order Godunov update for |grad u| = 1 with unit spacing, given the smaller neighbour per axis.
inline float godunov(float a, float b, float c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  float u = a + 1.0f;  // one neighbour
  if (u > b) {
    const float d = a - b;
    u = 0.5f * (a + b + std::sqrt(2.0f - d * d));  // two neighbours
    if (u > c) {
      const float s = a + b + c, q = a * a + b * b + c * c;
      u = (s + std::sqrt(std::max(0.0f, s * s - 3.0f * (q - 1.0f)))) / 3.0f;  // three neighbours
    }
  }
  return u;
}

// Everything the per-point update needs, hoisted out of the loops.
struct SweepContext {
  float* dist;
  std::int32_t* src;
  const std::uint8_t* pinned;
  const SurfacePoint* pts;
  std::int32_t none;
  int n[3];
  std::ptrdiff_t sy, sz;
  std::ptrdiff_t up[3];  // offset to the upstream neighbour per axis (already visited in this sweep)
  int dir[3];
  float maxDist, tol;
};

// Updates point (i, j, k) at flat index p; returns true if its value dropped by more than tol.
template <bool kClosestPoint>
inline bool updatePoint(const SweepContext& c, int i, int j, int k, std::ptrdiff_t p) {
  if (c.pinned[p]) return false;
  float* dist = c.dist;
  const float old = dist[p];
  if constexpr (kClosestPoint) {
    const bool upX = c.dir[0] > 0 ? i > 0 : i + 1 < c.n[0];
    const bool upY = c.dir[1] > 0 ? j > 0 : j + 1 < c.n[1];
    const bool upZ = c.dir[2] > 0 ? k > 0 : k + 1 < c.n[2];
    const std::int32_t cur = c.src[p];
    const glm::vec3 P{float(i), float(j), float(k)};
    // Only the 3 upstream neighbours (just updated in this sweep): the downstream ones were offered at their
    // own update in an earlier sweep, and the 8 orderings cover every direction. Evaluated without branches
    // (a missing neighbour reads the sentinel far away) because the winners are unpredictable.
    const std::int32_t s0 = upX ? c.src[p - c.up[0]] : c.none;
    const std::int32_t s1 = upY ? c.src[p - c.up[1]] : c.none;
    const std::int32_t s2 = upZ ? c.src[p - c.up[2]] : c.none;
    // Settled regions: every neighbour already shares this point's sample (or has none), nothing to compare.
    if (((s0 == cur) | (s0 == c.none)) & ((s1 == cur) | (s1 == c.none)) & ((s2 == cur) | (s2 == c.none)))
      return false;
    const float d0 = distance2(c.pts[s0], P), d1 = distance2(c.pts[s1], P), d2 = distance2(c.pts[s2], P);
    // Ties go to the smaller index so the choice does not depend on the neighbour visiting order.
    std::int32_t best = s0;
    float bestD2 = d0;
    const bool take1 = d1 < bestD2 || (d1 == bestD2 && s1 < best);
    best = take1 ? s1 : best;
    bestD2 = take1 ? d1 : bestD2;
    const bool take2 = d2 < bestD2 || (d2 == bestD2 && s2 < best);
    best = take2 ? s2 : best;
    bestD2 = take2 ? d2 : bestD2;
    if (best != cur && bestD2 < old * old) {
      const float d = std::sqrt(bestD2);
      if (d <= c.maxDist) {
        dist[p] = d;
        c.src[p] = best;
        return old - d > c.tol;
      }
    }
    return false;
  } else {
    const bool xl = i > 0, xh = i + 1 < c.n[0], yl = j > 0, yh = j + 1 < c.n[1], zl = k > 0,
               zh = k + 1 < c.n[2];
    const float a = std::min(xl ? dist[p - 1] : kFar, xh ? dist[p + 1] : kFar);
    const float b = std::min(yl ? dist[p - c.sy] : kFar, yh ? dist[p + c.sy] : kFar);
    const float cc = std::min(zl ? dist[p - c.sz] : kFar, zh ? dist[p + c.sz] : kFar);
    const float u = godunov(a, b, cc);
    if (u < old && u <= c.maxDist) {
      dist[p] = u;
      return old - u > c.tol;
    }
    return false;
  }
}

// Sweeps one block in direction dir; returns true if a value dropped by more than tol.
// Each point's update is a chain of dependent loads and a square root on the previous point in its row, so
// rows are processed 4 at a time with a skew of one point (row r at step t does point t - r): every point
// still sees exactly the neighbour values of the plain row-by-row order (bitwise the same result), and the 4
// independent chains overlap in the core.
template <bool kClosestPoint>
bool sweepBlock(Workspace& ws, const BlockLayout& L, int bx, int by, int bz, const int dir[3], float maxDist,
                float tol) {
  SweepContext c;
  c.dist = ws.dist.data();
  c.src = ws.source.data();
  c.pinned = ws.pinned.data();
  c.pts = ws.sources.data();
  c.none = ws.none();
  for (int a = 0; a < 3; ++a) {
    c.n[a] = L.n[a];
    c.dir[a] = dir[a];
  }
  c.sy = L.n[0];
  c.sz = std::ptrdiff_t(L.n[0]) * L.n[1];
  c.up[0] = dir[0];
  c.up[1] = dir[1] * c.sy;
  c.up[2] = dir[2] * c.sz;
  c.maxDist = maxDist;
  c.tol = tol;
  const Span X = span(bx, L.size, L.n[0], dir[0]), Y = span(by, L.size, L.n[1], dir[1]),
             Z = span(bz, L.size, L.n[2], dir[2]);
  const int len = (X.end - X.begin) * X.step, rows = (Y.end - Y.begin) * Y.step;
  constexpr int kRows = 4;
  bool changed = false;
  for (int k = Z.begin; k != Z.end; k += Z.step) {
    int r0 = 0;
    for (; r0 + kRows <= rows; r0 += kRows) {
      int jr[kRows];
      std::ptrdiff_t base[kRows];
      for (int r = 0; r < kRows; ++r) {
        jr[r] = Y.begin + (r0 + r) * Y.step;
        base[r] = c.sy * jr[r] + c.sz * k;
      }
      for (int t = 0; t < len + kRows - 1; ++t)
        for (int r = 0; r < kRows; ++r) {
          const int q = t - r;
          if (q < 0 || q >= len) continue;
          const int i = X.begin + q * X.step;
          changed |= updatePoint<kClosestPoint>(c, i, jr[r], k, base[r] + i);
        }
    }
    for (; r0 < rows; ++r0) {
      const int j = Y.begin + r0 * Y.step;
      const std::ptrdiff_t base = c.sy * j + c.sz * k;
      for (int q = 0; q < len; ++q) {
        const int i = X.begin + q * X.step;
        changed |= updatePoint<kClosestPoint>(c, i, j, k, base + i);
      }
    }
  }
  return changed;
}

// The 8 orderings, each axis flipping at its own rate so consecutive sweeps differ in one sign.
constexpr int kDirections[8][3] = {{1, 1, 1},  {-1, 1, 1},  {1, -1, 1},  {-1, -1, 1},
                                   {1, 1, -1}, {-1, 1, -1}, {1, -1, -1}, {-1, -1, -1}};

}  // namespace

void EikonalSolver::markBand(const Workspace& ws, float maxDistance) {
  const int count = layout_.count();
  band_.assign(std::size_t(count), 1);
  if (!std::isfinite(maxDistance)) return;
  // Blocks holding a closest surface point, dilated (Chebyshev, in blocks) by the band width plus a cell of
  // slack.
  const int radius = int(std::ceil((maxDistance + 2.0f) / float(layout_.size)));
  if (radius >= std::max({layout_.blocks[0], layout_.blocks[1], layout_.blocks[2]})) return;
  std::fill(band_.begin(), band_.end(), 0);
  for (std::size_t n = 0; n < ws.sourceCount; ++n) {
    const SurfacePoint& q = ws.sources[n];
    int b[3];
    for (int a = 0; a < 3; ++a)
      b[a] = std::clamp(int(std::floor(q.p[a] + 0.5f)), 0, layout_.n[a] - 1) / layout_.size;
    band_[std::size_t(layout_.index(b[0], b[1], b[2]))] = 1;
  }
  for (int a = 0; a < 3; ++a) {  // separable max filter
    scratch_ = band_;
    for (int bz = 0; bz < layout_.blocks[2]; ++bz)
      for (int by = 0; by < layout_.blocks[1]; ++by)
        for (int bx = 0; bx < layout_.blocks[0]; ++bx) {
          int c[3] = {bx, by, bz};
          const int centre = c[a];
          std::uint8_t any = 0;
          for (int o = std::max(0, centre - radius);
               o <= std::min(layout_.blocks[a] - 1, centre + radius) && !any; ++o) {
            c[a] = o;
            any = scratch_[std::size_t(layout_.index(c[0], c[1], c[2]))];
          }
          band_[std::size_t(layout_.index(bx, by, bz))] = any;
        }
  }
}

int EikonalSolver::fill(Workspace& ws, const FillSettings& s, SweepStrategy& strategy) {
  if (ws.sourceCount == 0 || ws.shape.count() == 0) return 0;
  layout_.set(ws.shape.nx, ws.shape.ny, ws.shape.nz, s.blockSize);
  markBand(ws, s.maxDistance);
  const int count = layout_.count();
  lastChanged_.resize(std::size_t(count));
  for (int b = 0; b < count; ++b) lastChanged_[std::size_t(b)] = band_[std::size_t(b)] ? 0 : kNever;

  const BlockLayout& L = layout_;
  int sweep = 0;
  int rounds = 0;
  for (; rounds < s.maxIterations;) {
    ++rounds;
    bool converged = false;
    for (int d = 0; d < 8; ++d) {
      ++sweep;
      const int* dir = kDirections[d];
      const int g = sweep;
      strategy.sweep(L, dir, [&](int bx, int by, int bz) {
        const int b = L.index(bx, by, bz);
        if (!band_[std::size_t(b)]) return;
        // Unchanged inputs for 8 sweeps (one of each ordering) mean this update would change nothing.
        int recent = lastChanged_[std::size_t(b)];
        if (bx > 0) recent = std::max(recent, lastChanged_[std::size_t(b - 1)]);
        if (bx + 1 < L.blocks[0]) recent = std::max(recent, lastChanged_[std::size_t(b + 1)]);
        const int sy = L.blocks[0], sz = L.blocks[0] * L.blocks[1];
        if (by > 0) recent = std::max(recent, lastChanged_[std::size_t(b - sy)]);
        if (by + 1 < L.blocks[1]) recent = std::max(recent, lastChanged_[std::size_t(b + sy)]);
        if (bz > 0) recent = std::max(recent, lastChanged_[std::size_t(b - sz)]);
        if (bz + 1 < L.blocks[2]) recent = std::max(recent, lastChanged_[std::size_t(b + sz)]);
        if (recent < g - 8) return;
        const bool changed = s.closestPoint
                                 ? sweepBlock<true>(ws, L, bx, by, bz, dir, s.maxDistance, s.tolerance)
                                 : sweepBlock<false>(ws, L, bx, by, bz, dir, s.maxDistance, s.tolerance);
        if (changed) lastChanged_[std::size_t(b)] = g;
      });
      int latest = kNever;
      for (int b = 0; b < count; ++b) latest = std::max(latest, lastChanged_[std::size_t(b)]);
      if (latest < g - 7) {  // sweeps g-7 .. g changed nothing: converged
        converged = true;
        break;
      }
    }
    if (converged) break;
  }
  return rounds;
}

}  // namespace eddy::surface
