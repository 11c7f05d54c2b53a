// Scenes and measures the liquid's tests share (liquid_test.cpp, liquid_physics_test.cpp).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "engine/scene.h"
#include "engine/uniform_grid.h"
#include "sim/world.h"

namespace eddy::liquid_test {

inline SceneFile parse(const std::string& text, const std::string& name = "liquid.json") {
  return parseScene(text, name);
}

// A scene of one liquid box region in a closed box, with the given extra parameters (a JSON fragment).
inline std::string boxScene(const std::string& domainMax, const std::string& regionMax, double h,
                            const std::string& extra = "") {
  return R"({"version": 1, "name": "liquid", "parameters": {"liquid.model": "flip", "liquid.spacing": )" +
         std::to_string(h) + R"(, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": )" + domainMax +
         R"(, "fluid.ambient_density": 1.2, "time.cfl": 1.0)" + extra +
         R"(}, "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": )" + regionMax + "}]}";
}

inline float maxSpeed(const World& w) {
  float m = 0.0f;
  for (const glm::vec3& u : w.velocity()) m = std::max(m, glm::length(u));
  return m;
}

// The free surface's height above each (x, z) column of the SDF grid: the topmost sign change, linearly
// interpolated.
inline std::vector<float> surfaceHeights(const UniformGrid<float>& sdf) {
  std::vector<float> heights;
  for (int k = 0; k < sdf.nz(); ++k)
    for (int i = 0; i < sdf.nx(); ++i)
      for (int j = sdf.ny() - 2; j >= 0; --j) {
        const float a = sdf.at(i, j, k), b = sdf.at(i, j + 1, k);
        if (a < 0.0f && b >= 0.0f) {
          heights.push_back(sdf.position(i, j, k).y + sdf.spacing() * a / (a - b));
          break;
        }
      }
  return heights;
}

}  // namespace eddy::liquid_test
