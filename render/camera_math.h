// Camera frame and projection shared by the raymarcher (rays), the overlays (rasterised points and lines) and
// tests, so the two kinds of pass put a world point on the same pixel. Pure math, no GL.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "engine/frame_view.h"

namespace eddy {

// An orthonormal frame (forward, right, up) even for a degenerate up vector or eye == target.
inline void cameraBasis(const Camera& camera, glm::vec3& forward, glm::vec3& right, glm::vec3& up) {
  const glm::vec3 toTarget = camera.target - camera.eye;
  forward = glm::dot(toTarget, toTarget) > 1e-20f ? glm::normalize(toTarget) : glm::vec3(0.0f, 0.0f, -1.0f);
  glm::vec3 r = glm::cross(forward, camera.up);
  if (glm::dot(r, r) < 1e-12f)
    r = glm::cross(forward, std::abs(forward.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0));
  right = glm::normalize(r);
  up = glm::cross(right, forward);
}

// tan(fovY / 2) with the field of view clamped to [1, 179] degrees, as the renderer uses it.
inline float tanHalfFov(const Camera& camera) {
  return std::tan(0.5f * std::clamp(camera.fovYDegrees, 1.0f, 179.0f) * 3.14159265f / 180.0f);
}

// World -> clip space for GL, matching the raymarcher's pixel rays: ndc = (p.right / (z tan aspect),
// p.up / (z tan)) with z the depth along forward; depth maps [zNear, zFar] to [-1, 1] (clipping only).
inline glm::mat4 viewProjection(const Camera& camera, float aspect, float zNear = 1e-3f, float zFar = 1e4f) {
  glm::vec3 f, r, u;
  cameraBasis(camera, f, r, u);
  const float t = tanHalfFov(camera);
  const glm::vec3 sx = r / (t * aspect), sy = u / t;
  const float a = (zFar + zNear) / (zFar - zNear), b = -2.0f * zFar * zNear / (zFar - zNear);
  glm::mat4 m(0.0f);  // m[column][row]
  for (int c = 0; c < 3; ++c) {
    m[c][0] = sx[c];
    m[c][1] = sy[c];
    m[c][2] = a * f[c];
    m[c][3] = f[c];
  }
  m[3][0] = -glm::dot(sx, camera.eye);
  m[3][1] = -glm::dot(sy, camera.eye);
  m[3][2] = -a * glm::dot(f, camera.eye) + b;
  m[3][3] = -glm::dot(f, camera.eye);
  return m;
}

}  // namespace eddy
