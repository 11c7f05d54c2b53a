#include "sim/surface/feature_transform.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "engine/parallel.h"

namespace eddy::surface {
namespace {

// Columns processed together by the y and z passes (up to a whole x row): the strided walk along y or z then
// reads and writes contiguous runs of up to 512 bytes per lattice row instead of 4 bytes of each, which
// the prefetcher streams (16-column tiles left the z pass 2.4x slower than the y pass: one TLB and cache
// miss per 64 bytes at a 64 KiB stride).
constexpr int kTile = 128;
constexpr float kInf = std::numeric_limits<float>::infinity();

void ensure(FeatureTransform::Scratch& s, int n) {
  const std::size_t tileSize = std::size_t(n) * std::size_t(kTile);
  if (s.height.size() < tileSize) {
    s.height.resize(tileSize);
    s.feature.resize(tileSize);
    s.outHeight.resize(tileSize);
    s.outFeature.resize(tileSize);
  }
  if (s.rows.size() < std::size_t(n)) {
    s.rows.resize(std::size_t(n));
    s.vertex.resize(std::size_t(n));
    s.apex.resize(std::size_t(n));
    s.owner.resize(std::size_t(n));
    s.cutNum.resize(std::size_t(n));
    s.cutDen.resize(std::size_t(n));
  }
}

// out[q] = in[q] dilated by `reach` positions along a line of n flags (stride apart); reach < 0: unbounded
// (every position set as soon as one is).
void dilate(const std::uint8_t* in, std::uint8_t* out, int n, std::size_t stride, int reach) {
  if (reach < 0 || reach >= n) {
    std::uint8_t any = 0;
    for (int q = 0; q < n; ++q) any |= in[std::size_t(q) * stride];
    for (int q = 0; q < n; ++q) out[std::size_t(q) * stride] = any;
    return;
  }
  int last = std::numeric_limits<int>::min() / 2;  // last set input position at or before q + reach
  for (int q = 0; q < n; ++q) out[std::size_t(q) * stride] = 0;
  for (int q = 0; q < n; ++q) {
    if (!in[std::size_t(q) * stride]) continue;
    const int lo = std::max({0, q - reach, last + reach + 1}), hi = std::min(n - 1, q + reach);
    for (int r = lo; r <= hi; ++r) out[std::size_t(r) * stride] = 1;
    last = q;
  }
}

template <typename T>
inline void copyTile(T* dst, const T* src, int w) {
  std::memcpy(dst, src, std::size_t(w) * sizeof(T));
}

// One tile of up to kTile adjacent x-columns of a y or z line pass: element (column c, line position q) is
// at base + c + q * stride. Input rows whose flag is clear are empty (no feature within reach); output rows
// whose flag is clear are not written (the next pass will not read them). height/feature are updated in
// place: the whole tile is gathered before anything is written.
void envelopeTile(FeatureTransform::Scratch& s, float* height, std::int32_t* feature, std::size_t base,
                  std::size_t stride, int n, int w, const std::uint8_t* inFlag, const std::uint8_t* outFlag,
                  std::size_t flagStride, float limit2) {
  int rows = 0;
  for (int q = 0; q < n; ++q) {
    if (!inFlag[std::size_t(q) * flagStride]) continue;
    const std::size_t at = base + std::size_t(q) * stride;
    copyTile(&s.height[std::size_t(rows) * kTile], height + at, w);
    copyTile(&s.feature[std::size_t(rows) * kTile], feature + at, w);
    s.rows[std::size_t(rows)] = q;
    ++rows;
  }
  int* vertex = s.vertex.data();
  float* apex = s.apex.data();
  std::int32_t* owner = s.owner.data();
  double* cutNum = s.cutNum.data();
  double* cutDen = s.cutDen.data();
  for (int c = 0; c < w; ++c) {
    // Lower envelope of the parabolas (x - q)^2 + f(q) over the non-empty rows, in ascending q; a parabola
    // is dropped when the new one is below it over its whole interval (the classic test s <= cut[top]).
    // Each interval's left end s = num / den is kept as the fraction and compared by cross-multiplying
    // (den > 0): no division on the dependent chain (it was the pass's bottleneck), and exact in double for
    // integer heights.
    int top = -1;
    for (int r = 0; r < rows; ++r) {
      const float fq = s.height[std::size_t(r) * kTile + std::size_t(c)];
      if (!(fq <= limit2)) continue;  // no feature, or one that cannot bring any point into the band
      const int q = s.rows[std::size_t(r)];
      const double qd = double(q), hq = double(fq) + qd * qd;
      double num = -1.0, den = 0.0;  // -infinity
      while (top >= 0) {
        const double v = double(vertex[top]);
        num = hq - (double(apex[top]) + v * v);
        den = 2.0 * (qd - v);
        if (num * cutDen[top] > cutNum[top] * den) break;  // s > from[top]: keep it
        --top;
        num = -1.0;
        den = 0.0;
      }
      ++top;
      vertex[top] = q;
      apex[top] = fq;
      owner[top] = s.feature[std::size_t(r) * kTile + std::size_t(c)];
      cutNum[top] = num;
      cutDen[top] = den;
    }
    int e = 0;
    for (int q = 0; q < n; ++q) {
      if (!outFlag[std::size_t(q) * flagStride]) continue;
      float hq = kInf;
      std::int32_t fq = -1;
      if (top >= 0) {
        const double qd = double(q);
        // ties at a boundary stay with the earlier parabola
        while (e < top && cutNum[e + 1] < qd * cutDen[e + 1]) ++e;
        const float d = float(q) - float(vertex[e]);
        const float hh = d * d + apex[e];
        if (hh <= limit2) {
          hq = hh;
          fq = owner[e];
        }
      }
      s.outHeight[std::size_t(q) * kTile + std::size_t(c)] = hq;
      s.outFeature[std::size_t(q) * kTile + std::size_t(c)] = fq;
    }
  }
  for (int q = 0; q < n; ++q) {
    if (!outFlag[std::size_t(q) * flagStride]) continue;
    const std::size_t at = base + std::size_t(q) * stride;
    copyTile(height + at, &s.outHeight[std::size_t(q) * kTile], w);
    copyTile(feature + at, &s.outFeature[std::size_t(q) * kTile], w);
  }
}

}  // namespace

void FeatureTransform::fill(const Workspace& ws, float maxDistance, float clampCells, float h, float* out) {
  const GridShape& g = ws.shape;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  const std::size_t n = g.count(), sy = std::size_t(nx), sz = std::size_t(nx) * std::size_t(ny);
  const std::size_t rowCount = std::size_t(ny) * std::size_t(nz);
  if (height_.size() < n) {  // grows only
    height_.resize(n);
    feature_.resize(n);
  }
  rowX_.resize(rowCount);
  rowY_.resize(rowCount);
  rowZ_.resize(rowCount);

  // Reach: a point within maxDistance of the surface has a pinned point within maxDistance + sqrt(3) (the
  // corners of the cell holding its closest surface point); 2 cells of slack.
  const bool banded = std::isfinite(maxDistance) && ws.sourceCount > 0;
  const float reach = banded ? maxDistance + 2.0f : kInf;
  const float limit2 = banded ? reach * reach : kInf;
  const int reachCells = banded ? int(std::ceil(reach)) : -1;
  float* height = height_.data();
  std::int32_t* feature = feature_.data();
  const std::uint8_t* pinned = ws.pinned.data();

  // Pass x: per row, the nearest pinned point along the row (two scans). Rows without a pinned point are
  // empty and not written.
  for (std::size_t r = 0; r < rowCount; ++r) rowX_[r] = ws.sourceCount > 0 ? ws.rowPinned[r] : 0;
  parallel::forEach(
      0, rowCount,
      [&](std::size_t r) {
        if (!rowX_[r]) return;
        const std::size_t base = r * sy;
        const std::uint8_t* pin = pinned + base;
        float* hr = height + base;
        std::int32_t* fr = feature + base;
        int last = -1;
        for (int i = 0; i < nx; ++i) {
          if (pin[i]) last = i;
          fr[i] = last;  // nearest at or before i, as a row position for now
        }
        int next = -1;
        for (int i = nx - 1; i >= 0; --i) {
          if (pin[i]) next = i;
          const int before = fr[i];
          const int dl = before >= 0 ? i - before : std::numeric_limits<int>::max();
          const int dr = next >= 0 ? next - i : std::numeric_limits<int>::max();
          const int best = dl <= dr ? before : next;  // ties: the lower index
          const float d = float(std::min(dl, dr));
          if (d <= reach) {
            hr[i] = d * d;
            fr[i] = std::int32_t(base) + best;
          } else {
            hr[i] = kInf;
            fr[i] = -1;
          }
        }
      },
      16);

  // Pass y: per slice, rows within reach of a non-empty row; then the lower envelopes per tile of columns.
  parallel::forEach(0, std::size_t(nz), [&](std::size_t k) {
    dilate(rowX_.data() + std::size_t(ny) * k, rowY_.data() + std::size_t(ny) * k, ny, 1, reachCells);
  });
  const std::size_t tiles = (std::size_t(nx) + kTile - 1) / kTile;
  parallel::forEach(
      0, tiles * std::size_t(nz),
      [&](std::size_t t) {
        const std::size_t k = t / tiles, i0 = (t % tiles) * kTile;
        const std::uint8_t* in = rowX_.data() + std::size_t(ny) * k;
        bool any = false;
        for (int j = 0; j < ny && !any; ++j) any = in[j] != 0;
        if (!any) return;
        Scratch& s = scratch_.local();
        ensure(s, std::max(ny, nz));
        envelopeTile(s, height, feature, i0 + sz * k, sy, ny, int(std::min<std::size_t>(kTile, nx - i0)), in,
                     rowY_.data() + std::size_t(ny) * k, 1, limit2);
      },
      4);

  // Pass z: per (j), along k.
  parallel::forEach(0, std::size_t(ny), [&](std::size_t j) {
    dilate(rowY_.data() + j, rowZ_.data() + j, nz, std::size_t(ny), reachCells);
  });
  parallel::forEach(
      0, tiles * std::size_t(ny),
      [&](std::size_t t) {
        const std::size_t j = t / tiles, i0 = (t % tiles) * kTile;
        const std::uint8_t* in = rowY_.data() + j;
        bool any = false;
        for (int k = 0; k < nz && !any; ++k) any = in[std::size_t(k) * std::size_t(ny)] != 0;
        if (!any) return;
        Scratch& s = scratch_.local();
        ensure(s, std::max(ny, nz));
        envelopeTile(s, height, feature, i0 + sy * j, sz, nz, int(std::min<std::size_t>(kTile, nx - i0)), in,
                     rowZ_.data() + j, std::size_t(ny), limit2);
      },
      4);

  // Output: distance to the chosen sample, clamped and signed.
  const float* phi = ws.phi.data();
  const float* dist = ws.dist.data();
  const std::int32_t* source = ws.source.data();
  const SurfacePoint* pts = ws.sources.data();
  const float polish2 = kPolishRadius * kPolishRadius;
  const float clampW = clampCells * h;
  parallel::forEach(
      0, rowCount,
      [&](std::size_t r) {
        const std::size_t base = r * sy;
        float* o = out + base;
        const float* ph = phi + base;
        if (!rowZ_[r]) {  // nothing within reach: the clamp
          for (int i = 0; i < nx; ++i) o[i] = ph[i] > 0.0f ? -clampW : clampW;
          return;
        }
        const int j = int(r % std::size_t(ny)), k = int(r / std::size_t(ny));
        for (int i = 0; i < nx; ++i) {
          const std::size_t p = base + std::size_t(i);
          float d;
          if (pinned[p]) {
            d = dist[p];  // as identified
          } else if (feature[p] < 0) {
            d = kFar;
          } else {
            const std::int32_t f = feature[p];
            const glm::vec3 P{float(i), float(j), float(k)};
            float best = distance2(pts[source[f]], P);
            if (height[p] <= polish2) {
              // The samples of the nearest pinned points of the 6 face neighbours: where the nearest
              // lattice point and the nearest sample disagree, a neighbour's choice usually holds the
              // better sample (one Jacobi closest-point exchange, read-only, so order-independent).
              const std::size_t off[3] = {1, sy, sz};
              const int c[3] = {i, j, k}, m[3] = {nx, ny, nz};
              for (int a = 0; a < 3; ++a) {
                const std::int32_t lo = c[a] > 0 ? feature[p - off[a]] : -1;
                const std::int32_t hi = c[a] + 1 < m[a] ? feature[p + off[a]] : -1;
                if (lo >= 0 && lo != f) best = std::min(best, distance2(pts[source[lo]], P));
                if (hi >= 0 && hi != f) best = std::min(best, distance2(pts[source[hi]], P));
              }
            }
            d = std::sqrt(best);
          }
          const float v = std::min(d, clampCells) * h;
          o[i] = ph[i] > 0.0f ? -v : v;
        }
      },
      8);
}

}  // namespace eddy::surface
