#include "sim/density_splat.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "engine/error.h"
#include "engine/memory.h"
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

namespace {

constexpr std::size_t kBytesPerPoint = 16;  // density and SDF floats plus the surface workspace

std::string metres(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g m", v);
  return text;
}

// Refuses a grid of dims[0] x dims[1] x dims[2] points (as doubles, so that no product wraps) when it exceeds
// grid.max_points or the machine's memory. `what` describes how the size came about.
void checkGridSize(const double dims[3], const GridFit& fit, const std::string& what) {
  const double count = dims[0] * dims[1] * dims[2];
  char shape[160];
  std::snprintf(shape, sizeof shape, "%.0f x %.0f x %.0f = %.4g points", dims[0], dims[1], dims[2], count);
  const std::vector<std::string> params = {"grid.spacing", "grid.max_points"};
  if (count > double(fit.maxPoints)) {
    throw InputError(
        describe("", "grid.max_points",
                 what + " needs " + shape + ", more than grid.max_points = " + std::to_string(fit.maxPoints) +
                     "; increase grid.spacing or raise grid.max_points"),
        params);
  }
  const double bytes = count * double(kBytesPerPoint);
  if (bytes > double(memoryBudgetBytes())) {
    throw InputError(
        describe("", "grid.max_points",
                 what + " needs " + shape + " (about " + formatBytes(bytes) +
                     "), more than the memory budget of " + formatBytes(double(memoryBudgetBytes())) +
                     " (half this machine's memory); increase grid.spacing"),
        params);
  }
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
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double r = double(kernelScale) * double(v.radius[i]);
    lo = glm::min(lo, glm::dvec3(v.position[i]) - r);
    hi = glm::max(hi, glm::dvec3(v.position[i]) + r);
  }
  if (!std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z))
    throw NonFiniteError("stage splat: a vorton position or core radius is not finite");
  const double pad = double(fit.paddingCells) * fit.spacing;
  lo -= pad;
  hi += pad;
  double cells[3], dims[3];
  for (int a = 0; a < 3; ++a) {
    cells[a] = std::ceil((hi[a] - lo[a]) / fit.spacing);
    dims[a] = std::ceil((cells[a] + 1.0) / fit.multiple) * fit.multiple;
  }
  char box[160];
  std::snprintf(box, sizeof box, "%.4g x %.4g x %.4g m", hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
  checkGridSize(dims, fit,
                std::string("the density grid (stage splat) over the vortons' ") + box +
                    " at grid.spacing = " + metres(fit.spacing));
  for (int a = 0; a < 3; ++a) {
    // Centre the rounded-up grid on the vortons' box.
    lo[a] -= 0.5 * fit.spacing * (dims[a] - 1.0 - cells[a]);
  }
  g.shape = {int(dims[0]), int(dims[1]), int(dims[2])};
  g.origin = glm::vec3(lo);
  return g;
}

GridGeometry fixedGrid(glm::vec3 min, glm::vec3 max, const GridFit& fit) {
  GridGeometry g;
  g.spacing = fit.spacing;
  g.origin = min;
  double dims[3];
  for (int a = 0; a < 3; ++a) {
    dims[a] = std::floor((double(max[a]) - double(min[a])) / fit.spacing) + 1.0;
    if (!(dims[a] >= 1.0))
      throw InputError(describe("", "grid.max", "must exceed grid.min in every component"));
  }
  checkGridSize(dims, fit,
                "the fixed density grid (grid.min to grid.max) at grid.spacing = " + metres(fit.spacing));
  g.shape = {int(dims[0]), int(dims[1]), int(dims[2])};
  return g;
}

void DensitySplatter::splat(const Vortons& v, float kernelScale, UniformGrid<float>& grid) {
  const SplatField density{v.densityExcess.data(), nullptr, &grid};
  splat(v, kernelScale, std::span<const SplatField>(&density, 1));
}

void DensitySplatter::splat(const Vortons& v, float kernelScale, std::span<const SplatField> fields) {
  if (fields.empty()) return;
  UniformGrid<float>& first = *fields[0].grid;
  for (const SplatField& f : fields) {
    if (!(f.grid->geometry() == first.geometry())) f.grid->reshape(first.geometry());
    f.grid->fill(0.0f);
  }
  const std::size_t n = v.size();
  const std::size_t nf = fields.size();
  if (n == 0 || first.empty()) return;
  const GridGeometry& g = first.geometry();
  const int nx = g.shape.nx, ny = g.shape.ny, nz = g.shape.nz;
  const float invH = 1.0f / g.spacing;
  const float cellVolume = g.spacing * g.spacing * g.spacing;

  // Per vorton: z range and, per field, its content over the sum of its weights inside the grid (the
  // weights factorize), so each field's total on the grid is the vortons' total content.
  kLo_.resize(n);
  kHi_.resize(n);
  norm_.resize(n * nf);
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
        for (std::size_t f = 0; f < nf; ++f) {
          const float value = fields[f].f32 ? fields[f].f32[j] : float(fields[f].f64[j]);
          norm_[j * nf + f] = total > 0.0f ? value * v.volume[j] / (total * cellVolume) : 0.0f;
        }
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
    float wx[64], by[64], wy[64];
    const int first = std::max(0, k - maxSpan);
    for (int start = first; start <= k; ++start) {
      for (std::uint32_t o = planeStart_[std::size_t(start)]; o < planeStart_[std::size_t(start) + 1]; ++o) {
        const std::uint32_t j = order_[o];
        if (kHi_[j] < k) continue;
        const float* norms = &norm_[std::size_t(j) * nf];
        bool any = false;
        for (std::size_t f = 0; f < nf; ++f) any = any || norms[f] != 0.0f;
        if (!any) continue;
        const glm::vec3 q0 = g.toLattice(v.position[j]);
        const glm::vec3 q(clampQ(q0.x, nx), clampQ(q0.y, ny), clampQ(q0.z, nz));
        const float r = cellRadius(kernelScale * v.radius[j] * invH);
        const float bz = bspline((float(k) - q.z) / r);
        if (bz == 0.0f) continue;
        const AxisSpan sx = span(q.x, r, nx), sy = span(q.y, r, ny);
        const int cx = std::min(sx.hi - sx.lo + 1, 64), cy = std::min(sy.hi - sy.lo + 1, 64);
        for (int a = 0; a < cx; ++a) wx[a] = bspline((float(sx.lo + a) - q.x) / r);
        for (int b = 0; b < cy; ++b) by[b] = bspline((float(sy.lo + b) - q.y) / r);
        for (std::size_t f = 0; f < nf; ++f) {
          const float wz = bz * norms[f];
          if (wz == 0.0f) continue;
          for (int b = 0; b < cy; ++b) wy[b] = by[b] * wz;
          UniformGrid<float>& grid = *fields[f].grid;
          for (int b = 0; b < cy; ++b) {
            float* row = &grid.at(sx.lo, sy.lo + b, k);
            for (int a = 0; a < cx; ++a) row[a] += wx[a] * wy[b];
          }
        }
      }
    }
  });
}

}  // namespace eddy
