#include "sim/density_splat.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

// Cubic B-spline of support radius 1 scaled to have value 1 at 0 (normalization happens per vorton).
inline float bspline(float t) {
  t = std::abs(t) * 2.0f;  // the standard B3 has support [-2, 2]
  if (t >= 2.0f) return 0.0f;
  if (t < 1.0f) return (4.0f - 6.0f * t * t + 3.0f * t * t * t) * (1.0f / 4.0f);
  const float u = 2.0f - t;
  return u * u * u * (1.0f / 4.0f);
}

struct AxisSpan {
  int lo, hi;  // inclusive point range (may be empty: lo > hi)
};

inline AxisSpan span(float q, float r, int n) {
  const int lo = std::max(0, int(std::ceil(q - r)));
  const int hi = std::min(n - 1, int(std::floor(q + r)));
  return {lo, hi};
}

// Support radius in cells: never narrower than a cell, never wider than the 64-point scratch rows.
inline float cellRadius(float r) {
  return std::clamp(r, 0.5f, 31.0f);
}

// Clamp a lattice coordinate into the grid so that a vorton outside a fixed grid still deposits its mass.
inline float clampQ(float q, int n) {
  return std::clamp(q, 0.0f, float(n - 1));
}

}  // namespace

GridGeometry fitGrid(const Vortons& v, float kernelScale, const GridFit& fit) {
  GridGeometry g;
  g.spacing = fit.spacing;
  if (v.empty()) {
    g.shape = {fit.multiple, fit.multiple, fit.multiple};
    g.origin = glm::vec3(-0.5f * fit.spacing * float(fit.multiple - 1));
    return g;
  }
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const float r = kernelScale * v.radius[i];
    lo = glm::min(lo, v.position[i] - r);
    hi = glm::max(hi, v.position[i] + r);
  }
  const float pad = float(fit.paddingCells) * fit.spacing;
  lo -= pad;
  hi += pad;
  std::size_t count = 1;
  int dims[3];
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil((hi[a] - lo[a]) / fit.spacing);
    if (!(cells < 1e6)) throw NonFiniteError("grid fit: vortons spread over a non-finite or enormous box");
    int n = int(cells) + 1;
    n = (n + fit.multiple - 1) / fit.multiple * fit.multiple;
    dims[a] = n;
    count *= std::size_t(n);
    // Centre the rounded-up grid on the vortons' box.
    lo[a] -= 0.5f * fit.spacing * float(n - 1 - int(cells));
  }
  if (count > fit.maxPoints) {
    throw InputError(describe("", "grid.spacing",
                              "the density grid would need " + std::to_string(dims[0]) + "x" +
                                  std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                                  " points, more than grid.max_points = " + std::to_string(fit.maxPoints) +
                                  "; increase grid.spacing"));
  }
  g.shape = {dims[0], dims[1], dims[2]};
  g.origin = lo;
  return g;
}

void DensitySplatter::splat(const Vortons& v, float kernelScale, UniformGrid<float>& grid) {
  grid.fill(0.0f);
  const std::size_t n = v.size();
  if (n == 0 || grid.empty()) return;
  const GridGeometry& g = grid.geometry();
  const int nx = g.shape.nx, ny = g.shape.ny, nz = g.shape.nz;
  const float invH = 1.0f / g.spacing;
  const float cellVolume = g.spacing * g.spacing * g.spacing;

  // Per vorton: z range and the normalization 1 / (sum of weights inside the grid), which factorizes.
  kLo_.resize(n);
  kHi_.resize(n);
  norm_.resize(n);
  parallel::forEach(
      0, n,
      [&](std::size_t j) {
        const glm::vec3 q0 = g.toLattice(v.position[j]);
        const glm::vec3 q(clampQ(q0.x, nx), clampQ(q0.y, ny), clampQ(q0.z, nz));
        const float r = cellRadius(kernelScale * v.radius[j] * invH);
        float sums[3];
        const int ns[3] = {nx, ny, nz};
        for (int a = 0; a < 3; ++a) {
          const AxisSpan s = span(q[a], r, ns[a]);
          float sum = 0.0f;
          for (int i = s.lo; i <= s.hi; ++i) sum += bspline((float(i) - q[a]) / r);
          sums[a] = sum;
          if (a == 2) {
            kLo_[j] = s.lo;
            kHi_[j] = s.hi;
          }
        }
        const float total = sums[0] * sums[1] * sums[2];
        norm_[j] = total > 0.0f ? v.densityExcess[j] * v.volume[j] / (total * cellVolume) : 0.0f;
      },
      1024);

  // Counting sort of vortons by their first plane (stable: ascending index within a plane).
  planeStart_.assign(std::size_t(nz) + 1, 0);
  for (std::size_t j = 0; j < n; ++j) ++planeStart_[std::size_t(kLo_[j]) + 1];
  for (int k = 0; k < nz; ++k) planeStart_[std::size_t(k) + 1] += planeStart_[std::size_t(k)];
  order_.resize(n);
  {
    std::vector<std::uint32_t> cursor(planeStart_.begin(), planeStart_.end() - 1);
    for (std::size_t j = 0; j < n; ++j) order_[cursor[std::size_t(kLo_[j])]++] = std::uint32_t(j);
  }
  int maxSpan = 0;
  for (std::size_t j = 0; j < n; ++j) maxSpan = std::max(maxSpan, kHi_[j] - kLo_[j]);

  parallel::forEach(0, std::size_t(nz), [&](std::size_t kk) {
    const int k = int(kk);
    float wx[64], wy[64];
    const int first = std::max(0, k - maxSpan);
    for (int start = first; start <= k; ++start) {
      for (std::uint32_t o = planeStart_[std::size_t(start)]; o < planeStart_[std::size_t(start) + 1]; ++o) {
        const std::uint32_t j = order_[o];
        if (kHi_[j] < k || norm_[j] == 0.0f) continue;
        const glm::vec3 q0 = g.toLattice(v.position[j]);
        const glm::vec3 q(clampQ(q0.x, nx), clampQ(q0.y, ny), clampQ(q0.z, nz));
        const float r = cellRadius(kernelScale * v.radius[j] * invH);
        const float wz = bspline((float(k) - q.z) / r) * norm_[j];
        if (wz == 0.0f) continue;
        const AxisSpan sx = span(q.x, r, nx), sy = span(q.y, r, ny);
        const int cx = std::min(sx.hi - sx.lo + 1, 64), cy = std::min(sy.hi - sy.lo + 1, 64);
        for (int a = 0; a < cx; ++a) wx[a] = bspline((float(sx.lo + a) - q.x) / r);
        for (int b = 0; b < cy; ++b) wy[b] = bspline((float(sy.lo + b) - q.y) / r) * wz;
        for (int b = 0; b < cy; ++b) {
          float* row = &grid.at(sx.lo, sy.lo + b, k);
          for (int a = 0; a < cx; ++a) row[a] += wx[a] * wy[b];
        }
      }
    }
  });
}

}  // namespace eddy
