// OrbitCamera: orbit / dolly / pan around a target, as mouse drags want it, producing an eddy::Camera.
// Pure math (no GL, no window): a UI feeds it mouse deltas, the renderer takes camera(). The orbit turns
// about the camera's up vector as given at construction (the world's "up"), so the horizon stays level.
#pragma once

#include "engine/frame_view.h"

namespace eddy {

class OrbitCamera {
 public:
  // Takes target, distance, direction, up and field of view from `camera`; camera() then returns the same
  // eye and target (up becomes normalised, and a pitch beyond the limits below is clamped). An eye on the
  // target gets distance 1e-3; an up vector of zero length becomes +y.
  explicit OrbitCamera(const Camera& camera = Camera{});

  // Turns the eye around the target: dxRadians about the up axis (positive: the eye moves to the camera's
  // right, the scene turns left), dyRadians in elevation (positive: the eye rises). Elevation stays within
  // +-kMaxPitch so the view never flips over the pole.
  void orbit(float dxRadians, float dyRadians);
  // Multiplies the eye-target distance by factor (< 1 moves closer); factors <= 0 or non-finite are ignored.
  // The distance stays in [1e-3, 1e6].
  void dolly(float factor);
  // Moves eye and target together in the view plane by dx, dy times the visible height at the target
  // (pass mouse pixels / window height): positive dx moves the camera right, positive dy moves it up, so the
  // scene follows a drag with the opposite sign.
  void pan(float dx, float dy);

  Camera camera() const;
  float distance() const { return distance_; }
  float yaw() const { return yaw_; }      // radians
  float pitch() const { return pitch_; }  // radians, in [-kMaxPitch, kMaxPitch]

  static constexpr float kMaxPitch = 1.55334f;  // 89 degrees

 private:
  glm::vec3 target_, upAxis_, axisA_, axisB_;  // (axisA_, axisB_, upAxis_): orthonormal, right-handed
  float distance_ = 1.0f, yaw_ = 0.0f, pitch_ = 0.0f, fovYDegrees_ = 45.0f;
};

}  // namespace eddy
