// What the renderer may see of a simulated frame: read-only views, no simulation types.
// The World fills one after each step; the pointers stay valid until the World's next step.
#pragma once

#include <cstdint>
#include <span>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"

namespace eddy {

struct Camera {
  glm::vec3 eye{0.0f, 0.6f, 3.0f};
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fovYDegrees = 45.0f;
};

// A solid body as the renderer sees it: an analytic shape in its own frame (x' = conjugate(orientation) *
// (x - position)), with the signed distance (positive in the fluid) of sim/bodies/shapes.h. `size` and
// `thickness` by shape (all in m, already multiplied by the body's scale):
//   Plane    : the ground; the renderer draws it at render.ground_height, so it skips this entry
//   Sphere   : size.x = radius
//   Box      : size = half extents
//   Capsule  : size.x = radius, size.y = half length of the axis segment (along the body's y)
//   Cylinder : size.x = radius, size.y = half height (axis along y)
//   OpenBox  : size = the cavity's half extents, open at +y; walls and floor `thickness` thick outside it
//   Bowl     : size.x = the inner radius of a hemispherical shell opening to +y, `thickness` thick
//   Tank     : size = the closed cavity's half extents; walls `thickness` thick outside it
//   Mesh     : a closed triangle mesh; size = the half extents of a box about the origin that holds it, and
//              `sdf` its signed distance on a lattice in the body's frame (outside the lattice's box the
//              distance is that of the box combined with the box's boundary value)
enum class BodyShape : int { Plane = 0, Sphere, Box, Capsule, Cylinder, OpenBox, Bowl, Tank, Mesh };
struct BodyView {
  BodyShape shape = BodyShape::Sphere;
  glm::vec3 position{0.0f};
  glm::quat orientation{1.0f, 0.0f, 0.0f, 0.0f};
  glm::vec3 size{0.1f};
  float thickness = 0.0f;
  glm::vec3 velocity{0.0f};         // of the body's origin (m/s), for the debug overlay
  glm::vec3 angularVelocity{0.0f};  // rad/s
  glm::vec3 color{0.6f};            // linear RGB albedo
  // Mesh only: the body-frame signed distance lattice (shared by every body of the same mesh and scale; it
  // lives as long as the bodies, and its contents never change once built), else null; and a number unique
  // to that lattice and its contents (the renderer's texture cache keys on it with the address).
  const UniformGrid<float>* sdf = nullptr;
  std::uint64_t sdfId = 0;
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
  std::span<const BodyView> bodies;                 // the scene's solid bodies (empty: none)
  // Velocity on a lattice (for the velocity-arrow debug overlay); null when the solver keeps none.
  const UniformGrid<glm::vec3>* velocity = nullptr;
  std::int64_t step = 0;
  double time = 0.0;
};

}  // namespace eddy
