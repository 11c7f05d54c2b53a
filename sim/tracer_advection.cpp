#include "sim/tracer_advection.h"

#include "engine/parallel.h"

namespace eddy {

void advectInField(std::span<glm::vec3> x, double dt, RkScheme scheme,
                   const std::function<glm::vec3(const glm::vec3&)>& u) {
  const float h = float(dt);
  if (scheme == RkScheme::Midpoint2) {
    parallel::forEach(
        0, x.size(),
        [&](std::size_t i) {
          const glm::vec3 k1 = u(x[i]);
          const glm::vec3 k2 = u(x[i] + 0.5f * h * k1);
          x[i] += h * k2;
        },
        1024);
    return;
  }
  parallel::forEach(
      0, x.size(),
      [&](std::size_t i) {
        const glm::vec3 k1 = u(x[i]);
        const glm::vec3 k2 = u(x[i] + 0.5f * h * k1);
        const glm::vec3 k3 = u(x[i] + h * (2.0f * k2 - k1));
        x[i] += (h / 6.0f) * (k1 + 4.0f * k2 + k3);
      },
      1024);
}

}  // namespace eddy
