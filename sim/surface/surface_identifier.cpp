#include "sim/surface/surface_identifier.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/parallel.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace eddy::surface {
namespace {

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Everything one slice pass needs; strides let the same code handle every axis.
struct Lattice {
  int n[3];
  std::size_t stride[3];
};

constexpr float kDiscRadius = 0.75f;  // cells; see SurfacePoint

inline bool inside(float phi) {
  return phi > 0.0f;
}

constexpr float kFinite = std::numeric_limits<float>::max();

// phi at a flat index, computed from the density exactly as the stored phi is (the same float expression,
// so bitwise the stored value), for neighbours in slices another task may still be writing.
struct PhiOf {
  const float* rho;
  float sign, threshold;
  float operator()(std::size_t p) const { return sign * (rho[p] - threshold); }
};

// Distance (lattice units) from pinned point p to the local surface and its closest point there.
inline float pinnedDistance(const PhiOf& phi, const Lattice& L, const int c[3], std::size_t p,
                            SurfacePoint& closest) {
  const float f0 = phi(p);
  const bool in = inside(f0);
  float d[3] = {kFar, kFar, kFar};  // nearest crossing per axis, in cells
  float dir[3] = {0.0f, 0.0f, 0.0f};
  float g[3] = {0.0f, 0.0f, 0.0f};  // central-difference gradient of phi
  for (int a = 0; a < 3; ++a) {
    const bool lo = c[a] > 0, hi = c[a] + 1 < L.n[a];
    const float fl = lo ? phi(p - L.stride[a]) : f0, fh = hi ? phi(p + L.stride[a]) : f0;
    if (lo && inside(fl) != in) {
      d[a] = f0 / (f0 - fl);
      dir[a] = -1.0f;
    }
    if (hi && inside(fh) != in) {
      const float t = f0 / (f0 - fh);
      if (t < d[a]) {
        d[a] = t;
        dir[a] = 1.0f;
      }
    }
    g[a] = (lo && hi) ? 0.5f * (fh - fl) : (fh - fl);
  }
  const glm::vec3 P{float(c[0]), float(c[1]), float(c[2])};
  int near = 0;
  for (int a = 1; a < 3; ++a)
    if (d[a] < d[near]) near = a;
  const glm::vec3 grad(g[0], g[1], g[2]);
  const float g2 = glm::dot(grad, grad);
  const bool gradOk = g2 > 0.0f && std::isfinite(g2);
  if (d[near] <= 0.0f) {  // the point lies on the surface
    closest.p = P;
    closest.n = gradOk ? grad / std::sqrt(g2) : glm::vec3(0.0f);
    closest.radius = gradOk ? kDiscRadius : 0.0f;
    return 0.0f;
  }
  glm::vec3 toCross(0.0f);
  toCross[near] = dir[near] * d[near];
  // Plane through the nearest crossing with the gradient's normal: exact for planes, handles tilted surfaces
  // whose other axis crossings lie beyond the neighbouring edges (where per-axis estimates overshoot).
  if (gradOk) {
    const glm::vec3 nrm = grad / std::sqrt(g2);
    const float s = glm::dot(toCross, nrm);
    // A gradient nearly parallel to the surface (thin features, cancelling differences) is not trusted.
    if (std::fabs(s) >= 0.25f * d[near]) {
      closest.p = P + s * nrm;
      closest.n = nrm;
      closest.radius = kDiscRadius;
      return std::fabs(s);
    }
  }
  // Fallback: plane through the nearest crossing on each axis, x.n = 1 with n_a = dir_a / d_a.
  glm::vec3 nv(0.0f);
  for (int a = 0; a < 3; ++a)
    if (d[a] < kFar) nv[a] = dir[a] / d[a];
  const float n2 = glm::dot(nv, nv);
  closest.p = P + nv / n2;
  closest.n = nv / std::sqrt(n2);
  closest.radius = kDiscRadius;
  return 1.0f / std::sqrt(n2);
}

// One x row: ph = phi of the row, pin = 1 where the sign differs from an x neighbour or from the same
// position of one of the nbs rows nb (the y and z neighbour rows; signs computed from the density, as phi
// is). c: scratch of nx + 2 bytes starting at c[-1]. Returns nonzero iff the row has a pinned point;
// nonFinite: whether the row holds a non-finite density. Branch-free, 16 points at a time.
template <bool kPhi>
int classifyRow(const float* r, float* ph, std::uint8_t* inside, std::uint8_t* c, std::uint8_t* pin,
                const float* const* nb, int nbs, int nx, float sign, float threshold, bool& nonFinite) {
  int i = 0, count = 0;
  bool bad = false;
#if defined(__SSE2__)
  const __m128 vs = _mm_set1_ps(sign), vt = _mm_set1_ps(threshold), zero = _mm_setzero_ps();
  const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), big = _mm_set1_ps(kFinite);
  auto mask4 = [&](const float* q) {
    return _mm_castps_si128(_mm_cmpgt_ps(_mm_mul_ps(vs, _mm_sub_ps(_mm_loadu_ps(q), vt)), zero));
  };
  auto mask16 = [&](const float* q) {
    return _mm_packs_epi16(_mm_packs_epi32(mask4(q), mask4(q + 4)),
                           _mm_packs_epi32(mask4(q + 8), mask4(q + 12)));
  };
  // Pass a: phi and the row's own signs (0xff inside), and the finiteness check.
  __m128 finite = _mm_castsi128_ps(_mm_set1_epi32(-1));
  for (; i + 16 <= nx; i += 16) {
    __m128i m[4];
    for (int u = 0; u < 4; ++u) {
      const __m128 v = _mm_loadu_ps(r + i + 4 * u);
      finite = _mm_and_ps(finite, _mm_cmple_ps(_mm_and_ps(v, absMask), big));
      const __m128 f = _mm_mul_ps(vs, _mm_sub_ps(v, vt));
      if constexpr (kPhi) _mm_storeu_ps(ph + i + 4 * u, f);
      m[u] = _mm_castps_si128(_mm_cmpgt_ps(f, zero));
    }
    const __m128i own = _mm_packs_epi16(_mm_packs_epi32(m[0], m[1]), _mm_packs_epi32(m[2], m[3]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(c + i), own);
    if constexpr (!kPhi)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(inside + i), _mm_and_si128(own, _mm_set1_epi8(1)));
  }
  bad = _mm_movemask_ps(finite) != 0xf;
#endif
  for (int t = i; t < nx; ++t) {
    const float v = r[t];
    bad |= !(std::fabs(v) <= kFinite);
    const float f = sign * (v - threshold);
    if constexpr (kPhi)
      ph[t] = f;
    else
      inside[t] = f > 0.0f;
    c[t] = f > 0.0f ? 0xff : 0;
  }
  nonFinite = bad;
  c[-1] = c[0];  // no neighbour beyond the ends: never a crossing
  c[nx] = c[nx - 1];
  i = 0;
#if defined(__SSE2__)
  const __m128i one = _mm_set1_epi8(1);
  for (; i + 16 <= nx; i += 16) {
    const __m128i own = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + i));
    __m128i acc =
        _mm_or_si128(_mm_xor_si128(own, _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + i - 1))),
                     _mm_xor_si128(own, _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + i + 1))));
    for (int b = 0; b < nbs; ++b) acc = _mm_or_si128(acc, _mm_xor_si128(own, mask16(nb[b] + i)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(pin + i), _mm_and_si128(acc, one));
    count |= _mm_movemask_epi8(acc);
  }
#endif
  for (; i < nx; ++i) {
    std::uint8_t acc = (c[i] ^ c[i - 1]) | (c[i] ^ c[i + 1]);
    for (int b = 0; b < nbs; ++b) acc |= c[i] ^ (sign * (nb[b][i] - threshold) > 0.0f ? 0xff : 0);
    pin[i] = acc & 1;
    count |= acc & 1;
  }
  return count;
}

}  // namespace

Identification identifySurface(const UniformGrid<float>& density, float threshold, bool liquidIsDense,
                               Workspace& ws, bool forSweeps) {
  const GridShape& shape = density.shape();
  ws.prepare(shape);
  const std::size_t n = shape.count();
  const float sign = liquidIsDense ? 1.0f : -1.0f;
  const float* rho = density.data();
  ws.prepareFor(forSweeps);
  float* phi = ws.phi.data();
  std::uint8_t* insideFlags = ws.inside.data();
  const int nx = shape.nx, ny = shape.ny, nz = shape.nz;
  const Lattice L{{nx, ny, nz}, {1, std::size_t(nx), std::size_t(nx) * std::size_t(ny)}};
  const std::size_t sy = L.stride[1], slice = L.stride[2];
  const PhiOf phiOf{rho, sign, threshold};

  // One pass per z-slice: phi, the pinned flags (a branch-free compare of the row against its x neighbours
  // and the 4 rows beside it, signs taken from the density directly so no slice waits for another), the row
  // flags, and the distance and sample of each pinned point (slice-local sample order, flat within the
  // slice), plus the first non-finite value of the slice.
  parallel::forEach(0, std::size_t(nz), [&](std::size_t k) {
    // Per slice, not per thread: a thread-specific buffer held by a static lives in TBB's own
    // allocations, which LeakSanitizer does not scan, so it reported the buffers as leaks.
    std::vector<std::uint8_t>& in = ws.sliceRow[k];
    if (in.size() < std::size_t(nx) + 2) in.resize(std::size_t(nx) + 2);
    std::uint8_t* c = in.data() + 1;  // c[-1] and c[nx] are padding
    std::vector<SurfacePoint>& samples = ws.sliceSamples[k];
    std::vector<std::uint32_t>& at = ws.slicePoints[k];
    samples.clear();
    at.clear();
    std::size_t firstBad = kNone;
    for (int j = 0; j < ny; ++j) {
      const std::size_t base = sy * std::size_t(j) + slice * k;
      const float* r = rho + base;
      std::uint8_t* pin = ws.pinned.data() + base;
      const float* nb[4];
      int nbs = 0;
      if (j > 0) nb[nbs++] = r - sy;
      if (j + 1 < ny) nb[nbs++] = r + sy;
      if (k > 0) nb[nbs++] = r - slice;
      if (k + 1 < std::size_t(nz)) nb[nbs++] = r + slice;
      bool nonFinite = false;
      const int count = forSweeps ? classifyRow<true>(r, phi + base, nullptr, c, pin, nb, nbs, nx, sign,
                                                      threshold, nonFinite)
                                  : classifyRow<false>(r, nullptr, insideFlags + base, c, pin, nb, nbs, nx,
                                                       sign, threshold, nonFinite);
      if (nonFinite && firstBad == kNone)
        for (int i = 0; i < nx; ++i)
          if (!std::isfinite(r[i])) {
            firstBad = base + std::size_t(i);
            break;
          }
      ws.rowPinned[std::size_t(j) + std::size_t(ny) * k] = count > 0;
      if (!count) continue;
      int cc[3] = {0, j, int(k)};
      for (cc[0] = 0; cc[0] < nx; ++cc[0]) {
        if (!pin[cc[0]]) continue;
        const std::size_t p = base + std::size_t(cc[0]);
        SurfacePoint s;
        s.dist = pinnedDistance(phiOf, L, cc, p, s);
        if (forSweeps) ws.dist[p] = s.dist;
        ws.source[p] = std::int32_t(samples.size());  // slice-local for now
        samples.push_back(s);
        at.push_back(std::uint32_t(p));
      }
    }
    ws.sliceBad[k] = firstBad;
  });
  std::size_t bad = kNone;
  for (int k = 0; k < nz; ++k) bad = std::min(bad, ws.sliceBad[std::size_t(k)]);
  if (bad != kNone) {
    const std::size_t i = bad % std::size_t(nx), j = (bad / std::size_t(nx)) % std::size_t(ny),
                      k = bad / (std::size_t(nx) * std::size_t(ny));
    throw InputError(describe("", "density",
                              "non-finite value " + std::to_string(rho[bad]) + " at (i, j, k) = (" +
                                  std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) +
                                  "); every value must be finite"));
  }

  std::size_t total = 0;
  for (int k = 0; k < nz; ++k) {
    ws.sliceCount[std::size_t(k)] = total;
    total += ws.sliceSamples[std::size_t(k)].size();
  }
  ws.sliceCount[std::size_t(nz)] = total;
  // Capacity is kept between frames; it only grows when a frame has more surface than any before.
  if (ws.sources.capacity() < total + 1) ws.sources.reserve(total + 1 + total / 4);
  ws.sources.resize(total + 1);
  ws.sourceCount = total;
  // The sentinel: any distance to it is ~1e36, larger than every real one and still finite.
  ws.sources[total] = SurfacePoint{glm::vec3(1e18f), 0.0f, glm::vec3(0.0f), 0.0f};
  const std::int32_t none = ws.none();

  // Samples in flat order; pinned points' source becomes global. Touches only the pinned points.
  parallel::forEach(0, std::size_t(nz), [&](std::size_t k) {
    const std::size_t offset = ws.sliceCount[k];
    const std::vector<SurfacePoint>& samples = ws.sliceSamples[k];
    const std::vector<std::uint32_t>& at = ws.slicePoints[k];
    std::copy(samples.begin(), samples.end(), ws.sources.begin() + std::ptrdiff_t(offset));
    for (std::size_t s = 0; s < at.size(); ++s) ws.source[at[s]] = std::int32_t(offset + s);
  });

  if (forSweeps) {
    // The sweeping fills start every free point unknown (the feature transform never reads those).
    parallel::forRange(
        0, n,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t p = b; p < e; ++p)
            if (!ws.pinned[p]) {
              ws.dist[p] = kFar;
              ws.source[p] = none;
            }
        },
        1 << 14);
  }

  // Pass 4: free points diagonal to a pinned point start from the nearest of their 26 neighbours' closest
  // points. The sweeps exchange closest points between face neighbours only, and where the surface runs
  // diagonally a point 0.7 cells from it may have no pinned face neighbour; without this it starts ~0.7 cells
  // too far.
  // (Skipped, as an empty loop, for the feature-transform fill, which polishes those points itself.)
  const SurfacePoint* pts = ws.sources.data();
  parallel::forEach(0, forSweeps ? std::size_t(shape.nz) : 0, [&](std::size_t k) {
    const int kk = int(k);
    for (int j = 0; j < shape.ny; ++j) {
      bool near = false;
      for (int c = std::max(0, kk - 1); c <= std::min(shape.nz - 1, kk + 1) && !near; ++c)
        for (int b = std::max(0, j - 1); b <= std::min(shape.ny - 1, j + 1) && !near; ++b)
          near = ws.rowPinned[std::size_t(b) + std::size_t(shape.ny) * std::size_t(c)] != 0;
      if (!near) continue;
      for (int i = 0; i < shape.nx; ++i) {
        const std::size_t p = std::size_t(i) + L.stride[1] * std::size_t(j) + slice * k;
        if (ws.pinned[p]) continue;
        const glm::vec3 P{float(i), float(j), float(kk)};
        float best = kFar;
        std::int32_t bestSource = none;
        for (int c = std::max(0, kk - 1); c <= std::min(shape.nz - 1, kk + 1); ++c)
          for (int b = std::max(0, j - 1); b <= std::min(shape.ny - 1, j + 1); ++b)
            for (int a = std::max(0, i - 1); a <= std::min(shape.nx - 1, i + 1); ++a) {
              const std::size_t q = std::size_t(a) + L.stride[1] * std::size_t(b) + slice * std::size_t(c);
              if (!ws.pinned[q]) continue;
              const float d2 = distance2(pts[ws.source[q]], P);
              if (d2 < best) {
                best = d2;
                bestSource = ws.source[q];
              }
            }
        if (bestSource != none) {
          ws.dist[p] = std::sqrt(best);
          ws.source[p] = bestSource;
        }
      }
    }
  });

  Identification id;
  id.pinned = total;
  id.hasSurface = total > 0;
  id.anyInside = n > 0 && inside(phiOf(0));
  return id;
}

}  // namespace eddy::surface
