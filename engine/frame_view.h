// What the renderer may see of a simulated frame: read-only views, no simulation types.
// The World fills one after each step; the pointers stay valid until the World's next step.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"

namespace eddy {

struct Camera {
  glm::vec3 eye{0.0f, 0.6f, 3.0f};
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fovYDegrees = 45.0f;
};

struct FrameView {
  const UniformGrid<float>* sdf = nullptr;      // signed distance to the liquid surface, negative inside
  const UniformGrid<float>* density = nullptr;  // splatted density excess (for debug views)
  bool hasSurface = false;      // false: the SDF is a finite placeholder with no zero crossing
  float sdfMaxDistance = 0.0f;  // the SDF's clamp: values lie in [-max, max]; 0 = unbounded
  std::span<const glm::vec3> vortonPositions;
  std::span<const float> vortonVorticity;  // |omega| per vorton
  std::span<const glm::vec3> tracerPositions;
  // Volume fields splatted in the same pass as the density, on the density grid's lattice; null when the
  // scene carries none (no heat, smoke or combustion). Temperature is above fluid.ambient_temperature.
  const UniformGrid<float>* temperature = nullptr;  // K above ambient
  const UniformGrid<float>* smoke = nullptr;        // soot concentration (kg/m^3)
  const UniformGrid<float>* flame = nullptr;        // reaction heat release rate per volume, W/m^3
  float ambientTemperature = 293.15f;               // K, absolute temperature of the ambient fluid
  // Velocity on a lattice (for the velocity-arrow debug overlay); null when the solver keeps none.
  const UniformGrid<glm::vec3>* velocity = nullptr;
  std::int64_t step = 0;
  double time = 0.0;
};

}  // namespace eddy
