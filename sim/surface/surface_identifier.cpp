#include "sim/surface/surface_identifier.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "engine/error.h"
#include "engine/parallel.h"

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

// True if point (i,j,k) has a face neighbour on the other side of the surface.
inline bool nextToCrossing(const float* phi, const Lattice& L, const int c[3], std::size_t p) {
  const bool in = inside(phi[p]);
  for (int a = 0; a < 3; ++a) {
    if (c[a] > 0 && inside(phi[p - L.stride[a]]) != in) return true;
    if (c[a] + 1 < L.n[a] && inside(phi[p + L.stride[a]]) != in) return true;
  }
  return false;
}

// Distance (lattice units) from pinned point p to the local surface and its closest point there.
inline float pinnedDistance(const float* phi, const Lattice& L, const int c[3], std::size_t p,
                            SurfacePoint& closest) {
  const float f0 = phi[p];
  const bool in = inside(f0);
  float d[3] = {kFar, kFar, kFar};  // nearest crossing per axis, in cells
  float dir[3] = {0.0f, 0.0f, 0.0f};
  float g[3] = {0.0f, 0.0f, 0.0f};  // central-difference gradient of phi
  for (int a = 0; a < 3; ++a) {
    const bool lo = c[a] > 0, hi = c[a] + 1 < L.n[a];
    const float fl = lo ? phi[p - L.stride[a]] : f0, fh = hi ? phi[p + L.stride[a]] : f0;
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

}  // namespace

Identification identifySurface(const UniformGrid<float>& density, float threshold, bool liquidIsDense,
                               Workspace& ws, bool seedDiagonal) {
  const GridShape& shape = density.shape();
  ws.prepare(shape);
  const std::size_t n = shape.count();
  const float sign = liquidIsDense ? 1.0f : -1.0f;
  const float* rho = density.data();
  float* phi = ws.phi.data();

  // Pass 1: phi and the first non-finite value (deterministic: the minimum flat index over fixed chunks).
  const std::size_t bad = parallel::reduce(
      std::size_t(0), n, kNone,
      [&](std::size_t b, std::size_t e) {
        std::size_t first = kNone;
        for (std::size_t p = b; p < e; ++p) {
          const float v = rho[p];
          if (!std::isfinite(v) && first == kNone) first = p;
          phi[p] = sign * (v - threshold);
        }
        return first;
      },
      [](std::size_t a, std::size_t b) { return a < b ? a : b; }, 1 << 15);
  if (bad != kNone) {
    const std::size_t nx = std::size_t(shape.nx), ny = std::size_t(shape.ny);
    const std::size_t i = bad % nx, j = (bad / nx) % ny, k = bad / (nx * ny);
    throw InputError(describe("", "density",
                              "non-finite value " + std::to_string(rho[bad]) + " at (i, j, k) = (" +
                                  std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) +
                                  "); every value must be finite"));
  }

  const Lattice L{{shape.nx, shape.ny, shape.nz},
                  {1, std::size_t(shape.nx), std::size_t(shape.nx) * std::size_t(shape.ny)}};
  const std::size_t slice = L.stride[2];

  // Pass 2: pinned flags and per-slice counts (so sources can be laid out in flat order in parallel).
  parallel::forEach(0, std::size_t(shape.nz), [&](std::size_t k) {
    std::size_t count = 0;
    int c[3] = {0, 0, int(k)};
    for (c[1] = 0; c[1] < shape.ny; ++c[1])
      for (c[0] = 0; c[0] < shape.nx; ++c[0]) {
        const std::size_t p = std::size_t(c[0]) + L.stride[1] * std::size_t(c[1]) + slice * k;
        const bool pin = nextToCrossing(phi, L, c, p);
        ws.pinned[p] = pin ? 1 : 0;
        count += pin;
      }
    ws.sliceCount[k] = count;
  });
  // Rows holding a pinned point (pass 4 only visits rows next to one).
  parallel::forEach(0, std::size_t(shape.nz), [&](std::size_t k) {
    for (int j = 0; j < shape.ny; ++j) {
      const std::uint8_t* row = ws.pinned.data() + L.stride[1] * std::size_t(j) + slice * k;
      std::uint8_t any = 0;
      for (int i = 0; i < shape.nx; ++i) any |= row[i];
      ws.rowPinned[std::size_t(j) + std::size_t(shape.ny) * k] = any;
    }
  });
  std::size_t total = 0;
  for (int k = 0; k < shape.nz; ++k) {
    const std::size_t c = ws.sliceCount[std::size_t(k)];
    ws.sliceCount[std::size_t(k)] = total;
    total += c;
  }
  // Capacity is kept between frames; it only grows when a frame has more surface than any before.
  if (ws.sources.capacity() < total + 1) ws.sources.reserve(total + 1 + total / 4);
  ws.sources.resize(total + 1);
  ws.sourceCount = total;
  // The sentinel: any distance to it is ~1e36, larger than every real one and still finite.
  ws.sources[total] = SurfacePoint{glm::vec3(1e18f), 0.0f, glm::vec3(0.0f), 0.0f};
  const std::int32_t none = ws.none();

  // Pass 3: distances and closest points of the pinned points; everything else starts unknown.
  parallel::forEach(0, std::size_t(shape.nz), [&](std::size_t k) {
    std::size_t next = ws.sliceCount[k];
    int c[3] = {0, 0, int(k)};
    for (c[1] = 0; c[1] < shape.ny; ++c[1])
      for (c[0] = 0; c[0] < shape.nx; ++c[0]) {
        const std::size_t p = std::size_t(c[0]) + L.stride[1] * std::size_t(c[1]) + slice * k;
        if (ws.pinned[p]) {
          ws.dist[p] = pinnedDistance(phi, L, c, p, ws.sources[next]);
          ws.source[p] = std::int32_t(next);
          ++next;
        } else {
          ws.dist[p] = kFar;
          ws.source[p] = none;
        }
      }
  });

  // Pass 4: free points diagonal to a pinned point start from the nearest of their 26 neighbours' closest
  // points. The sweeps exchange closest points between face neighbours only, and where the surface runs
  // diagonally a point 0.7 cells from it may have no pinned face neighbour; without this it starts ~0.7 cells
  // too far.
  // (Skipped, as an empty loop, for the feature-transform fill, which polishes those points itself.)
  const SurfacePoint* pts = ws.sources.data();
  parallel::forEach(0, seedDiagonal ? std::size_t(shape.nz) : 0, [&](std::size_t k) {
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
  id.anyInside = n > 0 && inside(phi[0]);
  return id;
}

}  // namespace eddy::surface
