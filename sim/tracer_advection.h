// Explicit Runge-Kutta advection of points through a velocity field given as a function (a frozen grid, an
// analytic field in tests). The same tableaux as the World's vorton step.
#pragma once

#include <functional>
#include <span>

#include <glm/vec3.hpp>

namespace eddy {

enum class RkScheme { Midpoint2, Kutta3 };

// x <- x + dt * sum_j b_j k_j with k_j = u(x + dt sum_l a_jl k_l); parallel over points, deterministic.
void advectInField(std::span<glm::vec3> x, double dt, RkScheme scheme,
                   const std::function<glm::vec3(const glm::vec3&)>& velocity);

}  // namespace eddy
