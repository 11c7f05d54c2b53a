#include "sim/surface/eikonal_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#ifdef EDDY_SURFACE_TRACE
#include <atomic>
#include <cstdio>
static std::atomic<long> gProcessed{0};
#endif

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

// Sweeps one block in direction dir; returns true if a value dropped by more than tol.
template <bool kClosestPoint>
bool sweepBlock(Workspace& ws, const BlockLayout& L, int bx, int by, int bz, const int dir[3], float maxDist,
                float tol) {
  const int nx = L.n[0], ny = L.n[1], nz = L.n[2];
  const std::ptrdiff_t sy = nx, sz = std::ptrdiff_t(nx) * ny;
  float* dist = ws.dist.data();
  std::int32_t* src = ws.source.data();
  const std::uint8_t* pinned = ws.pinned.data();
  const SurfacePoint* pts = ws.sources.data();
  const std::int32_t none = ws.none();
  const Span X = span(bx, L.size, nx, dir[0]), Y = span(by, L.size, ny, dir[1]), Z = span(bz, L.size, nz, dir[2]);
  // Offsets to the upstream neighbour along each axis (the one this sweep has already visited).
  const std::ptrdiff_t dx = dir[0], dy = dir[1] * sy, dz = dir[2] * sz;
  bool changed = false;
  for (int k = Z.begin; k != Z.end; k += Z.step)
    for (int j = Y.begin; j != Y.end; j += Y.step) {
      const std::ptrdiff_t row = sy * j + sz * k;
      const bool yl = j > 0, yh = j + 1 < ny, zl = k > 0, zh = k + 1 < nz;
      const bool upY = dir[1] > 0 ? yl : yh, upZ = dir[2] > 0 ? zl : zh;
      for (int i = X.begin; i != X.end; i += X.step) {
        const std::ptrdiff_t p = row + i;
        if (pinned[p]) continue;
        const bool xl = i > 0, xh = i + 1 < nx;
        const bool upX = dir[0] > 0 ? xl : xh;
        const float old = dist[p];
        if constexpr (kClosestPoint) {
          const std::int32_t cur = src[p];
          const glm::vec3 P{float(i), float(j), float(k)};
          // Only the 3 upstream neighbours (just updated in this sweep): the downstream ones were offered at
          // their own update in an earlier sweep, and the 8 orderings cover every direction. Evaluated without
          // branches (a missing neighbour or source reads the sentinel far away) because the winners are
          // unpredictable.
          const std::int32_t s0 = upX ? src[p - dx] : none;
          const std::int32_t s1 = upY ? src[p - dy] : none;
          const std::int32_t s2 = upZ ? src[p - dz] : none;
          const float d0 = distance2(pts[s0], P), d1 = distance2(pts[s1], P), d2 = distance2(pts[s2], P);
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
            if (d <= maxDist) {
              if (old - d > tol) changed = true;
              dist[p] = d;
              src[p] = best;
            }
          }
        } else {
          const float a = std::min(xl ? dist[p - 1] : kFar, xh ? dist[p + 1] : kFar);
          const float b = std::min(yl ? dist[p - sy] : kFar, yh ? dist[p + sy] : kFar);
          const float c = std::min(zl ? dist[p - sz] : kFar, zh ? dist[p + sz] : kFar);
          const float u = godunov(a, b, c);
          if (u < old && u <= maxDist) {
            if (old - u > tol) changed = true;
            dist[p] = u;
          }
        }
      }
    }
  return changed;
}

// The 8 orderings, each axis flipping at its own rate so consecutive sweeps differ in one sign.
constexpr int kDirections[8][3] = {{1, 1, 1},   {-1, 1, 1},  {1, -1, 1}, {-1, -1, 1},
                                   {1, 1, -1},  {-1, 1, -1}, {1, -1, -1}, {-1, -1, -1}};

}  // namespace

void EikonalSolver::markBand(const Workspace& ws, float maxDistance) {
  const int count = layout_.count();
  band_.assign(std::size_t(count), 1);
  if (!std::isfinite(maxDistance)) return;
  // Blocks holding a closest surface point, dilated (Chebyshev, in blocks) by the band width plus a cell of slack.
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
          for (int o = std::max(0, centre - radius); o <= std::min(layout_.blocks[a] - 1, centre + radius) && !any;
               ++o) {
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
#ifdef EDDY_SURFACE_TRACE
        gProcessed.fetch_add(1, std::memory_order_relaxed);
#endif
        const bool changed = s.closestPoint ? sweepBlock<true>(ws, L, bx, by, bz, dir, s.maxDistance, s.tolerance)
                                            : sweepBlock<false>(ws, L, bx, by, bz, dir, s.maxDistance, s.tolerance);
        if (changed) lastChanged_[std::size_t(b)] = g;
      });
#ifdef EDDY_SURFACE_TRACE
      {
        int processed = 0;
        for (int b = 0; b < count; ++b) processed += lastChanged_[std::size_t(b)] == g;
        std::fprintf(stderr, "sweep %d changed blocks %d / %d, processed %ld\n", g, processed, count,
                     gProcessed.exchange(0));
      }
#endif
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
