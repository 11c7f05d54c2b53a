#include "render/orbit_camera.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "render/camera_math.h"

namespace eddy {

OrbitCamera::OrbitCamera(const Camera& camera) : target_(camera.target), fovYDegrees_(camera.fovYDegrees) {
  upAxis_ = glm::dot(camera.up, camera.up) > 1e-20f ? glm::normalize(camera.up) : glm::vec3(0.0f, 1.0f, 0.0f);
  // Any fixed pair completing the frame; yaw is measured from axisA_ towards axisB_.
  const glm::vec3 helper = std::abs(upAxis_.z) < 0.9f ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0);
  axisB_ = glm::normalize(glm::cross(helper, upAxis_));
  axisA_ = glm::cross(axisB_, upAxis_);
  const glm::vec3 offset = camera.eye - camera.target;
  const float length = glm::length(offset);
  distance_ = std::clamp(std::isfinite(length) ? length : 1.0f, 1e-3f, 1e6f);
  if (length > 1e-9f) {
    const glm::vec3 d = offset / length;
    pitch_ = std::clamp(std::asin(std::clamp(glm::dot(d, upAxis_), -1.0f, 1.0f)), -kMaxPitch, kMaxPitch);
    yaw_ = std::atan2(glm::dot(d, axisB_), glm::dot(d, axisA_));
  }
}

void OrbitCamera::orbit(float dxRadians, float dyRadians) {
  if (!std::isfinite(dxRadians) || !std::isfinite(dyRadians)) return;
  yaw_ = std::remainder(yaw_ + dxRadians, 2.0f * 3.14159265f);
  pitch_ = std::clamp(pitch_ + dyRadians, -kMaxPitch, kMaxPitch);
}

void OrbitCamera::dolly(float factor) {
  if (!(factor > 0.0f) || !std::isfinite(factor)) return;
  distance_ = std::clamp(distance_ * factor, 1e-3f, 1e6f);
}

void OrbitCamera::pan(float dx, float dy) {
  if (!std::isfinite(dx) || !std::isfinite(dy)) return;
  glm::vec3 forward, right, up;
  cameraBasis(camera(), forward, right, up);
  const float visibleHeight = 2.0f * distance_ * tanHalfFov(camera());
  target_ += (right * dx + up * dy) * visibleHeight;
}

Camera OrbitCamera::camera() const {
  const float c = std::cos(pitch_);
  // With (axisA_, axisB_, upAxis_) right-handed, d(direction)/d(yaw) is the camera's right vector.
  const glm::vec3 direction =
      c * (std::cos(yaw_) * axisA_ + std::sin(yaw_) * axisB_) + std::sin(pitch_) * upAxis_;
  Camera out;
  out.target = target_;
  out.eye = target_ + distance_ * direction;
  out.up = upAxis_;
  out.fovYDegrees = fovYDegrees_;
  return out;
}

}  // namespace eddy
