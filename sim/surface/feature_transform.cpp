#include "sim/surface/feature_transform.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#include "engine/parallel.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace eddy::surface {
namespace {

// Columns processed together by the y and z passes (up to a whole x row): the strided walk along y or z then
// reads and writes contiguous runs of up to 512 bytes per lattice row instead of 4 bytes of each, which
// the prefetcher streams (16-column tiles left the z pass 2.4x slower than the y pass: one TLB and cache
// miss per 64 bytes at a 64 KiB stride).
constexpr int kTile = 128;
// Row pitch of the gathered tile scratch, in elements: one cache line more than the tile, so a column walk
// (the envelope reads and writes column c of every gathered row) spreads over all L1 sets; at a pitch of
// 512 bytes it used 8 of 64, and the y + z passes ran about 12 % slower.
constexpr int kPitch = kTile + 16;
// Band flags are kept per segment of kSeg x-columns of a row (kTile is a multiple): a narrow band touches
// only the segments near the surface, not whole rows. 32 measured faster than 16 (likely: the window loop's
// per-position overhead spread over 8 vectors, not 4) and than 8.
constexpr int kSeg = 32;
// Columns whose lower envelopes are built in lockstep (independent dependency chains).
constexpr int kLanes = 4;
static_assert(kTile % kSeg == 0 && kSeg % 4 == 0 && kSeg % kLanes == 0);
constexpr float kInf = std::numeric_limits<float>::infinity();

void ensure(FeatureTransform::Scratch& s, int n) {
  const std::size_t tileSize = std::size_t(n) * std::size_t(kPitch);
  if (s.height.size() < tileSize) {
    s.height.resize(tileSize);
    s.feature.resize(tileSize);
    s.outHeight.resize(tileSize);
    s.outFeature.resize(tileSize);
  }
  if (s.rows.size() < std::size_t(n)) {
    s.rows.resize(std::size_t(n));
    s.stack.resize(std::size_t(kLanes) * (std::size_t(n) + 1));
    s.cand.resize(std::size_t(kLanes) * (std::size_t(n) + 1));
    s.start.resize(std::size_t(n) + 1);
    s.owner.resize(std::size_t(n) + 1);
    s.slots.resize(std::size_t(n));
    s.slotAt.resize(std::size_t(n));
  }
}

// o[i] = -clampW inside, +clampW outside (inside[i] is 0 or 1, so the product is exact); vectorized.
void clampRun(float* __restrict o, const std::uint8_t* __restrict inside, int n, float clampW) {
  for (int i = 0; i < n; ++i) o[i] = clampW * (1.0f - 2.0f * float(inside[i]));
}

// f(i) for every i < n with flags[i] != 0, ascending; 16 flags per test.
template <typename F>
inline void forEachSet(const std::uint8_t* flags, int n, F&& f) {
  int i = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (; i + 16 <= n; i += 16) {
    unsigned m = unsigned(_mm_movemask_epi8(
                     _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(flags + i)), zero))) ^
                 0xffffu;
    while (m) {
      f(i + __builtin_ctz(m));
      m &= m - 1;
    }
  }
#endif
  for (; i < n; ++i)
    if (flags[i]) f(i);
}

// n rows of `bytes` flags, `stride` apart: out row q = OR of the in rows within `reach` of q (reach < 0:
// of all rows), i.e. every flag dilated by reach positions across the rows. Byte-wise ORs over contiguous
// rows (vectorized), so the strided direction costs no strided access.
void dilate(const std::uint8_t* in, std::uint8_t* out, int n, std::size_t bytes, std::size_t stride,
            int reach) {
  auto orInto = [bytes](std::uint8_t* __restrict dst, const std::uint8_t* __restrict src) {
    for (std::size_t b = 0; b < bytes; ++b) dst[b] |= src[b];
  };
  if (reach < 0 || reach >= n) {
    std::memcpy(out, in, bytes);
    for (int q = 1; q < n; ++q) orInto(out, in + std::size_t(q) * stride);
    for (int q = 1; q < n; ++q) std::memcpy(out + std::size_t(q) * stride, out, bytes);
    return;
  }
  if (stride == bytes) {  // contiguous rows: 2 reach + 1 shifted ORs over the whole block
    const std::size_t total = std::size_t(n) * bytes;
    std::memcpy(out, in, total);
    for (int d = 1; d <= std::min(reach, n - 1); ++d) {
      const std::size_t shift = std::size_t(d) * bytes, len = total - shift;
      std::uint8_t* __restrict o = out;
      const std::uint8_t* __restrict a = in + shift;  // row q + d into row q
      for (std::size_t b = 0; b < len; ++b) o[b] |= a[b];
      std::uint8_t* __restrict o2 = out + shift;
      const std::uint8_t* __restrict a2 = in;  // row q - d into row q
      for (std::size_t b = 0; b < len; ++b) o2[b] |= a2[b];
    }
    return;
  }
  for (int q = 0; q < n; ++q) {
    std::uint8_t* o = out + std::size_t(q) * stride;
    const int lo = std::max(0, q - reach), hi = std::min(n - 1, q + reach);
    std::memcpy(o, in + std::size_t(lo) * stride, bytes);
    for (int p = lo + 1; p <= hi; ++p) orInto(o, in + std::size_t(p) * stride);
  }
}

template <typename T>
inline void copyTile(T* dst, const T* src, int w) {
  std::memcpy(dst, src, std::size_t(w) * sizeof(T));
}

// The band's short-window alternative to the envelope for one segment (columns [c0, c1)) of a tile: no
// parabola farther than `window` = floor(reach) positions can bring a point into the band, so each output
// is the minimum of f(p) + (q - p)^2 over the window, in ascending p with a strict compare (ties keep the
// lower p, as the envelope's do), computed as the envelope computes it (float, d * d + f): bitwise the
// envelope's result, branch-free over 4 columns at a time. slotAt[p]: gathered row of position p, or -1
// where the segment holds nothing within reach.
void windowSegment(FeatureTransform::Scratch& s, const int* slotAt, int n, int c0, int c1, int window,
                   const std::uint8_t* of, std::size_t flagStride, bool allOut, float limit2,
                   std::int32_t none) {
  constexpr int kVec = kSeg / 4;
  const int vecEnd = c0 + (c1 - c0) / 4 * 4, vecs = (vecEnd - c0) / 4;
  for (int q = 0; q < n; ++q) {
    if (!allOut && !of[std::size_t(q) * flagStride]) continue;
    const int lo = std::max(0, q - window), hi = std::min(n - 1, q + window);
    float* oh = &s.outHeight[std::size_t(q) * kPitch];
    std::int32_t* ofe = &s.outFeature[std::size_t(q) * kPitch];
#if defined(__SSE2__)
    __m128 bh[kVec];
    __m128i bf[kVec];
    for (int v = 0; v < kVec; ++v) {
      bh[v] = _mm_set1_ps(kInf);
      bf[v] = _mm_set1_epi32(none);
    }
    for (int p = lo; p <= hi; ++p) {
      const int r = slotAt[p];
      if (r < 0) continue;
      const float d = float(q) - float(p);
      const __m128 dd = _mm_set1_ps(d * d);
      const float* hr = &s.height[std::size_t(r) * kPitch + std::size_t(c0)];
      const std::int32_t* fr = &s.feature[std::size_t(r) * kPitch + std::size_t(c0)];
      for (int v = 0; v < vecs; ++v) {
        const __m128 h = _mm_add_ps(dd, _mm_loadu_ps(hr + 4 * v));
        const __m128i m = _mm_castps_si128(_mm_cmplt_ps(h, bh[v]));
        bh[v] = _mm_min_ps(h, bh[v]);  // = m ? h : bh (heights are never NaN)
        const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(fr + 4 * v));
        bf[v] = _mm_xor_si128(bf[v], _mm_and_si128(m, _mm_xor_si128(bf[v], f)));  // m ? f : bf
      }
    }
    const __m128 L2 = _mm_set1_ps(limit2), inf = _mm_set1_ps(kInf);
    const __m128i noneV = _mm_set1_epi32(none);
    for (int v = 0; v < vecs; ++v) {
      const __m128 in = _mm_cmple_ps(bh[v], L2);
      const __m128i ini = _mm_castps_si128(in);
      _mm_storeu_ps(oh + c0 + 4 * v, _mm_or_ps(_mm_and_ps(in, bh[v]), _mm_andnot_ps(in, inf)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(ofe + c0 + 4 * v),
                       _mm_or_si128(_mm_and_si128(ini, bf[v]), _mm_andnot_si128(ini, noneV)));
    }
    const int cTail = vecEnd;
#else
    const int cTail = c0;
    (void)vecs;
#endif
    for (int c = cTail; c < c1; ++c) {
      float best = kInf;
      std::int32_t bestF = none;
      for (int p = lo; p <= hi; ++p) {
        const int r = slotAt[p];
        if (r < 0) continue;
        const float d = float(q) - float(p);
        const float h = d * d + s.height[std::size_t(r) * kPitch + std::size_t(c)];
        if (h < best) {
          best = h;
          bestF = s.feature[std::size_t(r) * kPitch + std::size_t(c)];
        }
      }
      const bool in = best <= limit2;
      oh[c] = in ? best : kInf;
      ofe[c] = in ? bestF : none;
    }
  }
}

// Lower envelopes of the parabolas (x - q)^2 + f(q) of `lanes` (<= kLanes) adjacent columns [cb, cb + lanes)
// of a gathered tile over its `used` gathered rows s.slots[0..used) (ascending q), written to the tile's
// output (positions q with of[q * flagStride] set, or all where allOut). A parabola is dropped when the new
// one is below it over its whole interval (the classic test s <= cut[top]); the intersection s = num / den
// is compared by cross-multiplying with the top's interval end (den > 0, exact in double for integer
// heights). The columns advance in lockstep, one push or pop per column and step, branch-free (the pop
// loop's data-dependent exit cost about one mispredicted branch per parabola), so their dependency chains
// overlap; the result is the sequential algorithm's, stack for stack.
void envelopeColumns(FeatureTransform::Scratch& s, int cb, int lanes, int n, int used, const std::uint8_t* of,
                     std::size_t flagStride, bool allOut, float limit2, std::int32_t none) {
  using Parabola = FeatureTransform::Parabola;
  const std::size_t span = std::size_t(n) + 1;
  const int* slots = s.slots.data();
  int cnt[kLanes], top[kLanes], u[kLanes];
  Parabola* in[kLanes];
  Parabola* st[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    in[l] = &s.cand[std::size_t(l) * span];
    st[l] = &s.stack[std::size_t(l) * span];
    int m = 0;
    if (l < lanes) {  // the parabolas within reach, compacted (no branch on the height)
      const std::size_t c = std::size_t(cb + l);
      for (int k = 0; k < used; ++k) {
        const int r = slots[k];
        const float fq = s.height[std::size_t(r) * kPitch + c];
        const int q = s.rows[std::size_t(r)];
        const double qd = double(q);
        in[l][m] = Parabola{double(fq) + qd * qd, 0.0, 0.0, q, s.feature[std::size_t(r) * kPitch + c]};
        m += fq <= limit2;  // no feature (inf), or one that cannot bring any point into the band
      }
    }
    cnt[l] = m;
    if (m > 0) {
      st[l][0] = Parabola{in[l][0].lifted, -1.0, 0.0, in[l][0].q, in[l][0].f};  // interval from -infinity
      top[l] = 0;
      u[l] = 1;
    } else {
      st[l][0] = Parabola{0.0, -1.0, 0.0, 0, 0};  // never read back
      top[l] = 0;
      u[l] = 0;
    }
  }
  for (;;) {
    int active = 0;
#pragma GCC unroll 4
    for (int l = 0; l < kLanes; ++l) {
      const int t = top[l], v = u[l];
      const int act = v < cnt[l];
      active |= act;
      const Parabola& a = st[l][t];
      const Parabola& c = in[l][v];  // v <= cnt <= n: in bounds
      const double num = c.lifted - a.lifted, den = 2.0 * (double(c.q) - double(a.q));
      const int pop = int(t > 0) & int(num * a.den <= a.num * den);
      st[l][t + 1] = Parabola{c.lifted, num, den, c.q, c.f};  // pushed, or garbage above the new top
      top[l] = t + act * (1 - 2 * pop);
      u[l] = v + (act & (pop ^ 1));
    }
    if (!active) break;
  }
  int* start = s.start.data();
  int* owner = s.owner.data();
  for (int l = 0; l < lanes; ++l) {
    const int c = cb + l;
    float* oh = &s.outHeight[std::size_t(c)];
    std::int32_t* ofe = &s.outFeature[std::size_t(c)];
    if (cnt[l] == 0) {
      for (int q = 0; q < n; ++q) {
        oh[std::size_t(q) * kPitch] = kInf;
        ofe[std::size_t(q) * kPitch] = none;
      }
      continue;
    }
    const Parabola* e = st[l];
    const int T = top[l];
    // Each parabola owns the positions q > its interval's left end (ties stay with the earlier one): the
    // first is floor(x) + 1 = trunc(x + 1) for x clamped to [-1, n - 1] (exact: x = num / den is an integer
    // or at least 1 / den from one). Owner of q: the last parabola starting at or before it (prefix
    // maximum), so the fill has no per-parabola loop.
    for (int q = 0; q < n; ++q) owner[q] = 0;
    for (int k = 1; k <= T; ++k) {
      const double x = std::min(std::max(e[k].num / e[k].den, -1.0), double(n - 1));
      start[k] = int(x + 1.0);
    }
    for (int k = 1; k <= T; ++k) owner[start[k]] = k;  // ascending k: the later of equal starts wins
    int m = 0;
    const bool open = allOut && !(limit2 < kInf);  // unbounded: every position is written and in reach
    for (int q = 0; q < n; ++q) {
      m = std::max(m, owner[q]);
      if (!open && !of[std::size_t(q) * flagStride]) continue;
      const Parabola& p = e[m];
      const double pq = double(p.q);
      const float d = float(q) - float(p.q);
      const float hh = d * d + float(p.lifted - pq * pq);  // f(p.q) (exact: integers below 2^24)
      const bool inReach = open || hh <= limit2;
      oh[std::size_t(q) * kPitch] = inReach ? hh : kInf;
      ofe[std::size_t(q) * kPitch] = inReach ? p.f : none;
    }
  }
}

// One tile of up to kTile adjacent x-columns of a y or z line pass: element (column c, line position q) is
// at base + c + q * stride. The tile's columns fall in `segs` segments of kSeg; flag (q, g) =
// flag[q * flagStride + g]. An input segment whose flag is clear holds nothing within reach (it is not
// read); an output segment whose flag is clear is not written (the next pass will not read it).
// height/feature are updated in place: the tile is gathered (the flagged segments of each row with any,
// prefetched a few rows ahead) before anything is written.
// fn(c0, c1) for each run of consecutive flagged kSeg-column segments of a tile row w columns wide.
template <typename Fn>
inline void forFlaggedRuns(const std::uint8_t* flags, int segs, int w, Fn&& fn) {
  for (int g = 0; g < segs;) {
    if (!flags[g]) {
      ++g;
      continue;
    }
    int e = g + 1;
    while (e < segs && flags[e]) ++e;
    fn(g * kSeg, std::min(w, e * kSeg));
    g = e;
  }
}

void envelopeTile(FeatureTransform::Scratch& s, float* height, std::int32_t* feature, std::size_t base,
                  std::size_t stride, int n, int w, const std::uint8_t* inFlag, const std::uint8_t* outFlag,
                  std::size_t flagStride, float limit2, std::int32_t none, int window) {
  const int segs = (w + kSeg - 1) / kSeg;
  int rows = 0;
  constexpr int kAhead = 4;  // gather: prefetch the flagged segments of the row this far ahead
  for (int q = 0; q < n; ++q) {
    if (q + kAhead < n) {
      const std::uint8_t* f2 = inFlag + std::size_t(q + kAhead) * flagStride;
      const std::size_t at2 = base + std::size_t(q + kAhead) * stride;
      for (int g = 0; g < segs; ++g) {
        if (!f2[g]) continue;
        for (int c = g * kSeg, e = std::min(w, c + kSeg); c < e; c += 16) {
          __builtin_prefetch(height + at2 + std::size_t(c));
          __builtin_prefetch(feature + at2 + std::size_t(c));
        }
      }
    }
    const std::uint8_t* f = inFlag + std::size_t(q) * flagStride;
    std::uint8_t any = 0;
    for (int g = 0; g < segs; ++g) any |= f[g];
    if (!any) continue;
    const std::size_t at = base + std::size_t(q) * stride;
    forFlaggedRuns(f, segs, w, [&](int c0, int c1) {  // the other segments are never read
      copyTile(&s.height[std::size_t(rows) * kPitch + std::size_t(c0)], height + at + std::size_t(c0),
               c1 - c0);
      copyTile(&s.feature[std::size_t(rows) * kPitch + std::size_t(c0)], feature + at + std::size_t(c0),
               c1 - c0);
    });
    s.rows[std::size_t(rows)] = q;
    ++rows;
  }
  int* slots = s.slots.data();  // gathered rows whose segment flag is set
  for (int g = 0; g < segs; ++g) {
    int used = 0;
    for (int r = 0; r < rows; ++r)
      if (inFlag[std::size_t(s.rows[std::size_t(r)]) * flagStride + std::size_t(g)]) slots[used++] = r;
    bool allOut = true, anyOut = false;
    for (int q = 0; q < n; ++q) {
      const bool o = outFlag[std::size_t(q) * flagStride + std::size_t(g)] != 0;
      allOut &= o;
      anyOut |= o;
    }
    if (!anyOut) continue;
    const std::uint8_t* of = outFlag + std::size_t(g);
    if (window >= 0) {
      int* slotAt = s.slotAt.data();
      for (int q = 0; q < n; ++q) slotAt[q] = -1;
      for (int u = 0; u < used; ++u) slotAt[s.rows[std::size_t(slots[u])]] = slots[u];
      windowSegment(s, slotAt, n, g * kSeg, std::min(w, (g + 1) * kSeg), window, of, flagStride, allOut,
                    limit2, none);
      continue;
    }
    const int c0 = g * kSeg, c1 = std::min(w, c0 + kSeg);
    for (int cb = c0; cb < c1; cb += kLanes)
      envelopeColumns(s, cb, std::min(kLanes, c1 - cb), n, used, of, flagStride, allOut, limit2, none);
  }
  for (int q = 0; q < n; ++q) {
    const std::uint8_t* f = outFlag + std::size_t(q) * flagStride;
    const std::size_t at = base + std::size_t(q) * stride;
    forFlaggedRuns(f, segs, w, [&](int c0, int c1) {
      copyTile(height + at + std::size_t(c0), &s.outHeight[std::size_t(q) * kPitch + std::size_t(c0)],
               c1 - c0);
      copyTile(feature + at + std::size_t(c0), &s.outFeature[std::size_t(q) * kPitch + std::size_t(c0)],
               c1 - c0);
    });
  }
}

#if defined(__SSE2__)
// distance2 from the 4 lattice points (X, y, z) to the samples s[0..3], 4 at a time: the same IEEE operations
// in the same order as distance2 (no contraction without FMA), so bitwise its values.
inline __m128 distance2x4(const SurfacePoint* const s[4], __m128 X, __m128 Y, __m128 Z) {
  static_assert(offsetof(SurfacePoint, p) == 0 && offsetof(SurfacePoint, radius) == 12 &&
                    offsetof(SurfacePoint, n) == 16 && sizeof(SurfacePoint) == 32,
                "distance2x4 loads a SurfacePoint as two 4-float rows");
  const float *s0 = &s[0]->p.x, *s1 = &s[1]->p.x, *s2 = &s[2]->p.x, *s3 = &s[3]->p.x;
  __m128 px = _mm_loadu_ps(s0), py = _mm_loadu_ps(s1), pz = _mm_loadu_ps(s2), rad = _mm_loadu_ps(s3);
  _MM_TRANSPOSE4_PS(px, py, pz, rad);
  __m128 nx = _mm_loadu_ps(s0 + 4), ny = _mm_loadu_ps(s1 + 4), nz = _mm_loadu_ps(s2 + 4),
         pad = _mm_loadu_ps(s3 + 4);
  _MM_TRANSPOSE4_PS(nx, ny, nz, pad);
  const __m128 zero = _mm_setzero_ps();
  const __m128 vx = _mm_sub_ps(X, px), vy = _mm_sub_ps(Y, py), vz = _mm_sub_ps(Z, pz);
  const __m128 vv = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, vx), _mm_mul_ps(vy, vy)), _mm_mul_ps(vz, vz));
  const __m128 dn = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, nx), _mm_mul_ps(vy, ny)), _mm_mul_ps(vz, nz));
  const __m128 dn2 = _mm_mul_ps(dn, dn);
  const __m128 t = _mm_sqrt_ps(_mm_max_ps(_mm_sub_ps(vv, dn2), zero));
  const __m128 e = _mm_max_ps(_mm_sub_ps(t, rad), zero);
  return _mm_add_ps(dn2, _mm_mul_ps(e, e));
}
#endif

// One run [i0, i1) of reached points of row (j, k) in the output pass: d2[i] = distance2 from the point to
// the sample of its feature and, where its height is <= polish2, the minimum with the samples of its 6 face
// neighbours' features (fr: the row's features; nb[a]: the feature row beside it along y-, y+, z-, z+ or
// null outside the grid). Branch-free 4 at a time (a neighbour with the same feature or none gives the same
// or the sentinel's huge value, so taking the minimum over all 7 is the same as skipping those); feature
// indices are clamped to the sentinel before the loads, so lanes whose result is discarded stay in bounds.
void outputDistance2(const SurfacePoint* pts, std::int32_t none, const std::int32_t* fr,
                     const std::int32_t* const nb[4], const float* hr, float polish2, int nx, int i0, int i1,
                     int j, int k, float* d2) {
  const std::uint32_t last = std::uint32_t(none);
  auto at = [&](std::int32_t f) { return pts + std::min(std::uint32_t(f), last); };
  int i = i0;
#if defined(__SSE2__)
  const __m128 Y = _mm_set1_ps(float(j)), Z = _mm_set1_ps(float(k)), P2 = _mm_set1_ps(polish2);
  for (; i + 4 <= i1; i += 4) {
    const float fi = float(i);
    const __m128 X = _mm_set_ps(fi + 3.0f, fi + 2.0f, fi + 1.0f, fi);
    const __m128i ownF = _mm_loadu_si128(reinterpret_cast<const __m128i*>(fr + i));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(ownF, _mm_set1_epi32(none))) == 0xffff) {
      _mm_storeu_ps(d2 + i, _mm_set1_ps(kInf));  // none within reach: the clamp, as the sentinel gives
      continue;
    }
    const SurfacePoint* s[4] = {at(fr[i]), at(fr[i + 1]), at(fr[i + 2]), at(fr[i + 3])};
    const __m128 own = distance2x4(s, X, Y, Z);
    const __m128 near = _mm_cmple_ps(_mm_loadu_ps(hr + i), P2);
    if (!_mm_movemask_ps(near)) {
      _mm_storeu_ps(d2 + i, own);
      continue;
    }
    __m128 best = own;
    // A direction whose 4 features all equal the own ones adds nothing (skipped).
    auto same = [&](const std::int32_t* f) {
      return _mm_movemask_epi8(_mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(f)), ownF)) ==
             0xffff;
    };
    // x neighbours (i - 1 and i + 4 may lie outside the row: the sentinel there)
    if (i == 0 || !same(fr + i - 1)) {
      const SurfacePoint* lo[4] = {i > 0 ? at(fr[i - 1]) : pts + last, s[0], s[1], s[2]};
      best = _mm_min_ps(best, distance2x4(lo, X, Y, Z));
    }
    if (i + 4 >= nx || !same(fr + i + 1)) {
      const SurfacePoint* hi[4] = {s[1], s[2], s[3], i + 4 < nx ? at(fr[i + 4]) : pts + last};
      best = _mm_min_ps(best, distance2x4(hi, X, Y, Z));
    }
    for (int a = 0; a < 4; ++a) {
      if (!nb[a] || same(nb[a] + i)) continue;
      const std::int32_t* f = nb[a] + i;
      const SurfacePoint* q[4] = {at(f[0]), at(f[1]), at(f[2]), at(f[3])};
      best = _mm_min_ps(best, distance2x4(q, X, Y, Z));
    }
    _mm_storeu_ps(d2 + i, _mm_or_ps(_mm_and_ps(near, best), _mm_andnot_ps(near, own)));
  }
#endif
  for (; i < i1; ++i) {
    const glm::vec3 P{float(i), float(j), float(k)};
    float best = distance2(*at(fr[i]), P);
    if (hr[i] <= polish2) {
      if (i > 0) best = std::min(best, distance2(*at(fr[i - 1]), P));
      if (i + 1 < nx) best = std::min(best, distance2(*at(fr[i + 1]), P));
      for (int a = 0; a < 4; ++a)
        if (nb[a]) best = std::min(best, distance2(*at(nb[a][i]), P));
    }
    d2[i] = best;
  }
}

// o[i] = min(sqrt(d2[i]), clampCells) * h, negated where inside, for i in [i0, i1): 4 at a time (sqrt_ps is
// correctly rounded like std::sqrt, min_ps(clamp, x) is std::min(x, clamp) for non-NaN x, the sign flip is
// -v), so bitwise the scalar loop's values; std::sqrt alone would not vectorize (errno).
void finishRun(float* o, const float* d2, const std::uint8_t* inside, int i0, int i1, float clampCells,
               float h) {
  int i = i0;
#if defined(__SSE2__)
  const __m128 C = _mm_set1_ps(clampCells), H = _mm_set1_ps(h);
  const __m128i zero = _mm_setzero_si128(), sign = _mm_set1_epi32(std::int32_t(0x80000000u));
  for (; i + 4 <= i1; i += 4) {
    const __m128 v = _mm_mul_ps(_mm_min_ps(C, _mm_sqrt_ps(_mm_loadu_ps(d2 + i))), H);
    std::int32_t in4;
    std::memcpy(&in4, inside + i, 4);
    const __m128i in = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(in4), zero), zero);
    const __m128i flip = _mm_and_si128(_mm_cmpgt_epi32(in, zero), sign);
    _mm_storeu_ps(o + i, _mm_xor_ps(v, _mm_castsi128_ps(flip)));
  }
#endif
  for (; i < i1; ++i) {
    const float v = std::min(std::sqrt(d2[i]), clampCells) * h;
    o[i] = inside[i] ? -v : v;
  }
}

}  // namespace

void FeatureTransform::fill(const Workspace& ws, float maxDistance, float clampCells, float h, float* out) {
  const GridShape& g = ws.shape;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  const std::size_t n = g.count(), sy = std::size_t(nx), sz = std::size_t(nx) * std::size_t(ny);
  const std::size_t rowCount = std::size_t(ny) * std::size_t(nz);
  const int segs = (nx + kSeg - 1) / kSeg;  // segments per row
  const std::size_t S = std::size_t(segs);
  if (height_.size() < n) {  // grows only
    height_.resize(n);
    feature_.resize(n);
  }
  segX_.resize(rowCount * S);
  segY_.resize(rowCount * S);
  segZ_.resize(rowCount * S);

  // Reach: a point within maxDistance of the surface has a pinned point within maxDistance + sqrt(3) (the
  // corners of the cell holding its closest surface point); 2 cells of slack. The flags are dilated by one
  // cell more than the reach, so every face neighbour of a reached point lies in a written segment (the
  // polish reads it).
  const bool banded = std::isfinite(maxDistance) && ws.sourceCount > 0;
  const float reach = banded ? maxDistance + 2.0f : kInf;
  const float limit2 = banded ? reach * reach : kInf;
  const int reachCells = banded ? int(std::ceil(reach)) + 1 : -1;
  // Narrow bands: the y and z passes take the minimum over a window of floor(reach) positions instead of
  // the envelope (the same result; cheaper while the window is short).
  const int window = banded && reach <= float(maxWindow) ? int(std::floor(reach)) : -1;
  float* height = height_.data();
  std::int32_t* feature = feature_.data();
  const std::uint8_t* pinned = ws.pinned.data();
  const std::int32_t* source = ws.source.data();  // valid at pinned points
  const std::int32_t none = ws.none();            // the sentinel sample
  const bool anySurface = ws.sourceCount > 0;
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  auto lap = [&t0](double& ms) {
    const auto t = Clock::now();
    ms = std::chrono::duration<double, std::milli>(t - t0).count();
    t0 = t;
  };

  // Pass x: per row, the nearest pinned point along the row. Rows without a pinned point are empty and not
  // written. Segment flags: within reachCells (along x) of a pinned point.
  parallel::forEach(
      0, rowCount,
      [&](std::size_t r) {
        std::uint8_t* flag = segX_.data() + r * S;
        if (!anySurface || !ws.rowPinned[r]) {
          std::memset(flag, 0, S);
          return;
        }
        const std::size_t base = r * sy;
        const std::uint8_t* pin = pinned + base;
        float* hr = height + base;
        std::int32_t* fr = feature + base;
        if (reachCells < 0) {
          std::memset(flag, 1, S);
        } else {
          std::memset(flag, 0, S);
          forEachSet(pin, nx, [&](int i) {
            const int lo = std::max(0, i - reachCells) / kSeg, hi = std::min(nx - 1, i + reachCells) / kSeg;
            for (int t = lo; t <= hi; ++t) flag[t] = 1;
          });
        }
        // Between consecutive pinned points a < b the points up to (a + b) / 2 take a (ties: the lower
        // index), the rest b; before the first and after the last, that one. Straight fills per interval:
        // the points within reach get d^2 and the feature, the others (inf, none) where their segment is
        // flagged (no later pass reads the rest).
        const int reachInt = reachCells < 0 ? nx : int(std::floor(reach));
        auto unreached = [&](int i0, int i1) {
          for (int t = i0 / kSeg; t * kSeg < i1; ++t) {
            if (!flag[t]) continue;
            for (int i = std::max(i0, t * kSeg), e = std::min(i1, (t + 1) * kSeg); i < e; ++i) {
              hr[i] = kInf;
              fr[i] = none;
            }
          }
        };
        auto span = [&](int i0, int i1, int at, std::int32_t f) {  // [i0, i1) from pinned `at`
          const int lo = std::max(i0, at - reachInt), hi = std::min(i1, at + reachInt + 1);
          if (i0 < lo) unreached(i0, lo);
          for (int i = lo; i < hi; ++i) {
            const float d = float(i - at);
            hr[i] = d * d;
            fr[i] = f;
          }
          if (std::max(hi, i0) < i1) unreached(std::max(hi, i0), i1);
        };
        int prev = -1;
        std::int32_t prevF = none;
        auto pinnedAt = [&](int i) {
          const std::int32_t f = source[base + std::size_t(i)];  // its sample
          if (prev < 0) {
            span(0, i, i, f);
          } else {
            const int mid = (prev + i) / 2;
            span(prev + 1, mid + 1, prev, prevF);
            span(mid + 1, i, i, f);
          }
          hr[i] = 0.0f;
          fr[i] = f;
          prev = i;
          prevF = f;
        };
        forEachSet(pin, nx, pinnedAt);
        span(prev + 1, nx, prev, prevF);
      },
      16);

  lap(phases.x);

  // Pass y: per slice, segments within reach of a non-empty one; then the lower envelopes per tile of
  // columns.
  parallel::forEach(0, std::size_t(nz), [&](std::size_t k) {
    const std::size_t at = std::size_t(ny) * k * S;  // rows of S segment flags, along j
    dilate(segX_.data() + at, segY_.data() + at, ny, S, S, reachCells);
  });
  const std::size_t tiles = (std::size_t(nx) + kTile - 1) / kTile;
  const int tileSegs = kTile / kSeg;
  // One tile of w columns of the y or z pass (n lines `stride` apart from `base`; in/out: the lines' segment
  // flags, `flagStride` apart): skipped when no line has a flagged segment.
  auto tilePass = [&](std::size_t base, std::size_t stride, int n, int w, const std::uint8_t* in,
                      const std::uint8_t* out, std::size_t flagStride) {
    bool any = false;
    for (int q = 0; q < n && !any; ++q)
      for (int g = 0; g < (w + kSeg - 1) / kSeg; ++g)
        any |= in[std::size_t(q) * flagStride + std::size_t(g)] != 0;
    if (!any) return;
    Scratch& s = scratch_.local();
    ensure(s, std::max(ny, nz));
    envelopeTile(s, height, feature, base, stride, n, w, in, out, flagStride, limit2, none, window);
  };
  parallel::forEach(
      0, tiles * std::size_t(nz),
      [&](std::size_t t) {
        const std::size_t k = t / tiles, i0 = (t % tiles) * kTile;
        const int w = int(std::min<std::size_t>(kTile, nx - i0));
        const std::size_t at = std::size_t(ny) * k * S + (t % tiles) * std::size_t(tileSegs);
        tilePass(i0 + sz * k, sy, ny, w, segX_.data() + at, segY_.data() + at, S);
      },
      4);

  lap(phases.y);

  // Pass z: per (j), along k.
  const std::size_t sliceFlags = std::size_t(ny) * S, chunk = 512;  // slices of flags, along k, in chunks
  parallel::forEach(0, (sliceFlags + chunk - 1) / chunk, [&](std::size_t t) {
    const std::size_t b0 = t * chunk, b1 = std::min(sliceFlags, b0 + chunk);
    dilate(segY_.data() + b0, segZ_.data() + b0, nz, b1 - b0, sliceFlags, reachCells);
  });
  parallel::forEach(
      0, tiles * std::size_t(ny),
      [&](std::size_t t) {
        const std::size_t j = t / tiles, i0 = (t % tiles) * kTile;
        const int w = int(std::min<std::size_t>(kTile, nx - i0));
        const std::size_t at = j * S + (t % tiles) * std::size_t(tileSegs);
        tilePass(i0 + sy * j, sz, nz, w, segY_.data() + at, segZ_.data() + at, sliceFlags);
      },
      4);

  lap(phases.z);

  // Output: distance to the chosen sample, clamped and signed. Per run of reached segments of a row: the
  // tangent-disc distance^2 to the own feature's sample for every point (4 at a time), the polish only where
  // a face neighbour's feature differs, then sqrt, clamp and sign (vectorized), and the pinned points'
  // identified values on top. Segments out of reach get the clamp.
  const std::uint8_t* inside = ws.inside.data();
  const SurfacePoint* pts = ws.sources.data();
  const float polish2 = kPolishRadius * kPolishRadius;
  const float clampW = clampCells * h;
  constexpr std::size_t kAhead = 4;
  parallel::forEach(
      0, rowCount,
      [&](std::size_t r) {
        const std::size_t base = r * sy;
        float* o = out + base;
        const std::uint8_t* ph = inside + base;
        const std::uint8_t* flag = segZ_.data() + r * S;
        const int j = int(r % std::size_t(ny)), k = int(r / std::size_t(ny));
        const std::int32_t* fr = feature + base;
        const float* hr = height + base;
        // The feature rows beside this one (the polish reads them only at reached points, whose face
        // neighbours all lie in written segments).
        const std::int32_t* const nb[4] = {j > 0 ? fr - sy : nullptr, j + 1 < ny ? fr + sy : nullptr,
                                           k > 0 ? fr - sz : nullptr, k + 1 < nz ? fr + sz : nullptr};
        // Prefetch the reached runs of a row a few rows ahead (runs are short, so the hardware prefetcher
        // rarely catches them): its heights and features and the feature row beside it along z+.
        if (banded && r + kAhead < rowCount) {
          const std::size_t r2 = r + kAhead, b2 = r2 * sy;
          const std::uint8_t* f2 = segZ_.data() + r2 * S;
          const bool up = int(r2 / std::size_t(ny)) + 1 < nz;
          for (int sg = 0; sg < segs; ++sg) {
            if (!f2[sg]) continue;
            const std::size_t i0 = b2 + std::size_t(sg) * kSeg;
            const std::size_t i1 = std::min(b2 + sy, i0 + kSeg);
            for (std::size_t i = i0; i < i1; i += 16) {
              __builtin_prefetch(height + i);
              __builtin_prefetch(feature + i);
              if (up) __builtin_prefetch(feature + i + sz);
            }
          }
        }
        float* d2 = nullptr;  // per-thread row scratch, fetched at the first reached run
        for (int sg = 0; sg < segs;) {
          int e = sg + 1;
          while (e < segs && flag[e] == flag[sg]) ++e;
          const int i0 = sg * kSeg, i1 = std::min(nx, e * kSeg);
          if (!flag[sg]) {  // nothing within reach: the clamp
            clampRun(o + i0, ph + i0, i1 - i0, clampW);
            sg = e;
            continue;
          }
          sg = e;
          if (!d2) {
            Scratch& s = scratch_.local();
            if (s.rowD2.size() < std::size_t(nx)) s.rowD2.resize(std::size_t(nx));
            d2 = s.rowD2.data();
          }
          outputDistance2(pts, none, fr, nb, hr, polish2, nx, i0, i1, j, k, d2);
          // No feature: the sentinel's ~1e18 cells, i.e. the clamp.
          finishRun(o, d2, ph, i0, i1, clampCells, h);
        }
        if (!ws.rowPinned[r]) return;
        const std::uint8_t* pin = pinned + base;
        forEachSet(pin, nx, [&](int i) {
          const float v = std::min(pts[fr[i]].dist, clampCells) * h;  // as identified (own sample)
          o[i] = ph[i] ? -v : v;
        });
      },
      8);
  lap(phases.output);
}

}  // namespace eddy::surface
