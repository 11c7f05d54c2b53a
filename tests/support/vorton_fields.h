// Vorton configurations shared by the velocity tests and benchmarks.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <glm/geometric.hpp>

#include "sim/vortons.h"

namespace eddy::testing {

// n vortons with white-noise vorticity in a Gaussian cloud cut at radius 0.5 m around `center`: mean spacing
// h = 0.5 (4 pi / 3 / n)^(1/3), core radius 1.5 h (overlapping blobs, as the simulation uses), volume h^3.
inline Vortons randomVortonBlob(int n, std::uint32_t seed, glm::vec3 center = glm::vec3(0.0f)) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Vortons v;
  const float radius = 0.5f, h = radius * std::cbrt(4.18879f / float(n));
  for (int i = 0; i < n; ++i) {
    glm::vec3 x;
    do x = glm::vec3(g(rng), g(rng), g(rng)) * 0.4f * radius;
    while (glm::length(x) > radius);
    v.add(x + center, glm::vec3(g(rng), g(rng), g(rng)), 1.5f * h, h * h * h);
  }
  return v;
}

}  // namespace eddy::testing
