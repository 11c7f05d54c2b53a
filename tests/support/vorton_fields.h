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

// The same positions as randomVortonBlob with smooth, divergence-free vorticity: four Fourier modes
// a_m cos(k_m . x + phase_m) with a_m perpendicular to k_m and |k_m| = 2 pi / 0.4 m (a field a multipole
// method sees as it sees a simulation's, where white noise is its worst case).
inline Vortons smoothVortonBlob(int n, std::uint32_t seed, glm::vec3 center = glm::vec3(0.0f)) {
  Vortons v = randomVortonBlob(n, seed, center);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::uniform_real_distribution<float> phase(0.0f, 6.2831853f);
  glm::vec3 k[4], a[4];
  float ph[4];
  for (int m = 0; m < 4; ++m) {
    k[m] = glm::normalize(glm::vec3(g(rng), g(rng), g(rng))) * (6.2831853f / 0.4f);
    const glm::vec3 r(g(rng), g(rng), g(rng));
    a[m] = r - k[m] * (glm::dot(r, k[m]) / glm::dot(k[m], k[m]));
    ph[m] = phase(rng);
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    glm::vec3 w(0.0f);
    for (int m = 0; m < 4; ++m) w += a[m] * std::cos(glm::dot(k[m], v.position[i] - center) + ph[m]);
    v.vorticity[i] = w;
  }
  return v;
}

}  // namespace eddy::testing
