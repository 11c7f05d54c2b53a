#include "sim/stage.h"

#include <cmath>
#include <string>

#include "engine/error.h"

namespace eddy {

void checkFinite(std::span<const glm::vec3> values, const char* stage, std::int64_t step) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const glm::vec3& v = values[i];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      throw NonFiniteError("simulation went non-finite in stage '" + std::string(stage) + "' at step " +
                           std::to_string(step) + " (vorton " + std::to_string(i) +
                           "); try a smaller time.dt or time.cfl");
    }
  }
}

void checkFinite(std::span<const double> values, const char* stage, std::int64_t step) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw NonFiniteError("simulation went non-finite in stage '" + std::string(stage) + "' at step " +
                           std::to_string(step) + " (vorton " + std::to_string(i) +
                           "); try a smaller time.dt or time.cfl");
    }
  }
}

}  // namespace eddy
