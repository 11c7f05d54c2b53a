#include "sim/liquid/liquid_emitters.h"

#include <cmath>
#include <numbers>
#include <random>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"

namespace eddy {

bool isLiquidEmitter(const nlohmann::json& e) {
  if (!e.is_object() || !e.contains("type") || !e["type"].is_string()) return false;
  const std::string type = e["type"].get<std::string>();
  return type == "liquid_box" || type == "liquid_ball";
}

void emitLiquid(const nlohmann::json& emitters, const std::string& file, const LiquidEmission& emission,
                std::uint64_t seed, const ParticleBudget& budget, Vortons& out,
                std::vector<glm::vec3>& velocity) {
  if (!emitters.is_array()) return;
  const LiquidDomain& d = emission.domain;
  const float s = 0.5f * d.h;
  const glm::vec3 lo = d.min, hi = d.max();
  const int n[3] = {2 * d.nx, 2 * d.ny, 2 * d.nz};
  for (std::size_t e = 0; e < emitters.size(); ++e) {
    if (!isLiquidEmitter(emitters[e])) continue;
    const std::string prefix = "emitters[" + std::to_string(e) + "]";
    FieldReader r(emitters[e], file, prefix);
    const std::string type = r.text("type", {"liquid_box", "liquid_ball"});
    glm::vec3 rmin, rmax, centre(0.0f);
    float radius = 0.0f;
    glm::vec3 scale(1.0f);
    std::string where;
    if (type == "liquid_box") {
      rmin = r.vec3("min", -1e4, 1e4, std::nullopt, "m");
      rmax = r.vec3("max", -1e4, 1e4, std::nullopt, "m");
      if (!(rmin.x < rmax.x && rmin.y < rmax.y && rmin.z < rmax.z))
        throw InputError(describe(file, prefix + ".max", "must exceed min in every component"));
      where = prefix + ".max";
    } else {
      centre = r.vec3("center", -1e4, 1e4, std::nullopt, "m");
      radius = float(r.number("radius", 1e-5, 1e4, std::nullopt, "m"));
      scale = r.vec3("scale", 0.05, 20.0, glm::vec3(1.0f));
      rmin = centre - radius * scale;
      rmax = centre + radius * scale;
      where = prefix + ".radius";
    }
    const glm::vec3 u0 = r.vec3("velocity", -1e3, 1e3, glm::vec3(0.0f), "m/s");
    const float jitter = float(r.number("jitter", 0.0, 0.5, 0.0));
    r.finish();
    const float slack = 0.5f * d.h;  // the box's faces are snapped to whole cells
    for (int a = 0; a < 3; ++a) {
      if (rmin[a] < lo[a] - slack || rmax[a] > hi[a] + slack) {
        throw InputError(
            describe(file,
                     type == "liquid_box" ? prefix + (rmin[a] < lo[a] - slack ? ".min" : ".max") : where,
                     "reaches outside the liquid's box (liquid.domain_min to liquid.domain_max): the "
                     "liquid must start inside its container"),
            {"liquid.domain_min", "liquid.domain_max"});
      }
    }
    int i0[3], i1[3];
    double count = 1.0;
    for (int a = 0; a < 3; ++a) {
      i0[a] = std::clamp(int(std::floor((rmin[a] - lo[a]) / s)), 0, n[a]);
      i1[a] = std::clamp(int(std::ceil((rmax[a] - lo[a]) / s)), 0, n[a]);
      count *= double(std::max(i1[a] - i0[a], 0));
    }
    // A ball fills pi/6 of its bounding box.
    const double estimate = type == "liquid_ball" ? count * std::numbers::pi / 6.0 : count;
    if (double(out.size()) + estimate > double(budget.maxVortons)) {
      throw InputError(
          describe(file, where,
                   "would make about " + std::to_string(std::llround(estimate)) +
                       " liquid particles, more than the budget of " + std::to_string(budget.maxVortons) +
                       " (" + kRaiseVortonBudget + ", or increase liquid.spacing)"),
          {"liquid.spacing"});
    }
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + e);
    std::uniform_real_distribution<float> offset(-jitter, jitter);
    const std::size_t before = out.size();
    for (int k = i0[2]; k < i1[2]; ++k)
      for (int j = i0[1]; j < i1[1]; ++j)
        for (int i = i0[0]; i < i1[0]; ++i) {
          const glm::vec3 x = lo + s * glm::vec3(float(i) + 0.5f, float(j) + 0.5f, float(k) + 0.5f);
          const bool inside = type == "liquid_box" ? glm::all(glm::greaterThanEqual(x, rmin)) &&
                                                         glm::all(glm::lessThanEqual(x, rmax))
                                                   : glm::length((x - centre) / scale) <= radius;
          if (!inside) continue;
          if (emission.solid && emission.solid(x) < 0.5f * s) continue;
          const glm::vec3 jit =
              jitter > 0.0f ? s * glm::vec3(offset(rng), offset(rng), offset(rng)) : glm::vec3(0.0f);
          out.add(x + jit, glm::vec3(0.0f), s, s * s * s, emission.densityExcess);
          velocity.push_back(u0);
        }
    if (out.size() > budget.maxVortons) {
      throw InputError(
          describe(file, where,
                   "makes " + std::to_string(out.size()) + " particles in all, more than the budget of " +
                       std::to_string(budget.maxVortons) + " (" + kRaiseVortonBudget + ")"),
          {"liquid.spacing"});
    }
    if (out.size() == before) {
      throw InputError(
          describe(file, where,
                   "holds no liquid particle outside the solids (the region is smaller than half a "
                   "cell of liquid.spacing, or lies inside a body)"),
          {"liquid.spacing"});
    }
  }
}

}  // namespace eddy
