#include "sim/bodies/body_heat.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include <glm/geometric.hpp>

#include "engine/parallel.h"
#include "sim/dynamics/pse.h"
#include "sim/neighbors/cell_list.h"

namespace eddy {

double readSurfaceTemperature(FieldReader& r) {
  if (!r.has("temperature")) return 0.0;
  return r.number("temperature", 1.0, 1e4, std::nullopt, "K");
}

std::size_t seedHeatedBodies(Vortons& v, std::span<const Body> bodies, float h, const glm::vec3& origin) {
  if (!(h > 0.0f)) return 0;
  auto key = [](const glm::ivec3& k) {
    return (std::uint64_t(std::uint32_t(k.x) & 0x1fffff) << 42) |
           (std::uint64_t(std::uint32_t(k.y) & 0x1fffff) << 21) |
           std::uint64_t(std::uint32_t(k.z) & 0x1fffff);
  };
  auto node = [&](const glm::vec3& x) { return glm::ivec3(glm::round((x - origin) / h)); };
  std::unordered_set<std::uint64_t> occupied;
  std::size_t added = 0;
  for (const Body& b : bodies) {
    if (!(b.temperature > 0.0)) continue;
    if (occupied.empty())
      for (const glm::vec3& x : v.position) occupied.insert(key(node(x)));
    // The body's bounding box in the world, widened by the seeding layer.
    const glm::vec3 half = b.geometry.bounds();
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (int c = 0; c < 8; ++c) {
      const glm::vec3 corner((c & 1) ? half.x : -half.x, (c & 2) ? half.y : -half.y,
                             (c & 4) ? half.z : -half.z);
      lo = glm::min(lo, b.toWorld(corner));
      hi = glm::max(hi, b.toWorld(corner));
    }
    const glm::ivec3 k0 = node(lo - 2.0f * h), k1 = node(hi + 2.0f * h);
    const double nodes = double(k1.x - k0.x + 1) * (k1.y - k0.y + 1) * (k1.z - k0.z + 1);
    if (nodes > 1e8) continue;  // a body far larger than the lattice spacing: no seeding
    for (int z = k0.z; z <= k1.z; ++z)
      for (int y = k0.y; y <= k1.y; ++y)
        for (int x = k0.x; x <= k1.x; ++x) {
          const glm::ivec3 k(x, y, z);
          const glm::vec3 p = origin + h * glm::vec3(k);
          const float d = b.distance(p);
          if (!(d >= 0.5f * h && d < 2.0f * h) || !occupied.insert(key(k)).second) continue;
          v.add(p, glm::vec3(0.0f), h, h * h * h);
          ++added;
        }
  }
  return added;
}

void SurfaceConduction::prepare(const Vortons& v, std::span<const Body> bodies,
                                const std::optional<Plane>& plane, double ambientTemperature, float epsilon) {
  walls_.clear();
  eps_ = epsilon;
  if (v.empty() || !(epsilon > 0.0f)) return;
  const float cutoff = pseCutoff(epsilon);
  auto add = [&](const Body* body, const Plane* wall, double temperature) {
    Wall w;
    w.excess = temperature - ambientTemperature;
    w.body = body ? body - bodies.data() : -1;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const glm::vec3 x = v.position[i];
      const float d = body ? body->distance(x) : wall->distance(x);
      if (!(d < cutoff)) continue;
      const glm::vec3 normal = body ? body->normal(x, 0.1f * epsilon) : wall->normal;
      w.near.push_back(i);
      w.at.push_back(x);
      w.image.push_back(x - 2.0f * d * normal);
    }
    if (w.near.empty()) return;
    w.cells.build(w.at, CellList::cellSizeFor(cutoff));
    walls_.push_back(std::move(w));
  };
  for (const Body& b : bodies)
    if (b.temperature > 0.0) add(&b, nullptr, b.temperature);
  if (plane && plane->temperature > 0.0) add(nullptr, &*plane, plane->temperature);
}

double SurfaceConduction::addRates(const Vortons& v, double diffusivity, std::span<double> rate,
                                   std::span<double> perBody) {
  const double e2 = double(eps_) * eps_;
  const float cutoff = pseCutoff(eps_);
  // kappa / eps^2 times the kernel's C / eps^3: the PSE pair coefficient before V_j exp(-r^2 / eps^2).
  const double coef = diffusivity / e2 * pseKernelConstant() / (e2 * eps_);
  double total = 0.0;
  for (Wall& w : walls_) {
    w.rate.resize(w.near.size());
    // dT_i/dt += kappa / eps^2 sum_j (T~_j - T_i) V_j eta_eps(x_i - x~_j) over the images x~_j, whose
    // temperature is the odd reflection T~_j = 2 T_s - T_j. |x_i - x_j| <= |x_i - x~_j|, so the images that
    // matter belong to neighbours within the cutoff.
    parallel::forEach(
        0, w.near.size(),
        [&](std::size_t a) {
          const double ti = v.temperature[w.near[a]];
          double r = 0.0;
          w.cells.forEachNeighbor(w.at[a], cutoff, [&](std::size_t b, float) {
            const glm::vec3 d = w.at[a] - w.image[b];
            const double r2 = double(glm::dot(d, d));
            if (!(r2 < double(cutoff) * cutoff)) return;
            const std::size_t j = w.near[b];
            r += double(v.volume[j]) * std::exp(-r2 / e2) * (2.0 * w.excess - v.temperature[j] - ti);
          });
          w.rate[a] = coef * r;
        },
        256);
    double wall = 0.0;
    for (std::size_t a = 0; a < w.near.size(); ++a) {
      rate[w.near[a]] += w.rate[a];
      wall += w.rate[a] * v.volume[w.near[a]];
    }
    total += wall;
    if (w.body >= 0 && std::size_t(w.body) < perBody.size()) perBody[std::size_t(w.body)] += wall;
  }
  return total;
}

}  // namespace eddy
