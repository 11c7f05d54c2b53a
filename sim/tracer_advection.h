// Explicit Runge-Kutta advection of points through a velocity field given as a callable (a frozen grid, an
// analytic field in tests). The same tableaux as the World's vorton step.
#pragma once

#include <cstddef>
#include <span>

#include <glm/vec3.hpp>

#include "engine/parallel.h"

namespace eddy {

enum class RkScheme { Midpoint2, Kutta3 };

// x <- x + dt * sum_j b_j k_j with k_j = u(x + dt sum_l a_jl k_l); parallel over points, deterministic.
// `u` is any callable glm::vec3(const glm::vec3&): a template, so a grid's sample inlines into the loop
// (a std::function cost an indirect call per stage and point).
template <typename Velocity>
void advectInField(std::span<glm::vec3> x, double dt, RkScheme scheme, const Velocity& u) {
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
