// OrbitCamera: round trip from a Camera, orbit / dolly / pan geometry, and the pitch limit. Pure math.
#include "render/orbit_camera.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "render/camera_math.h"

namespace eddy {
namespace {

void expectNear(const glm::vec3& a, const glm::vec3& b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

TEST(OrbitCamera, ReproducesTheCameraItWasBuiltFrom) {
  for (const Camera c : {Camera{}, Camera{{0.0f, 0.55f, 1.75f}, {0.0f, 0.3f, 0.0f}, {0, 1, 0}, 45.0f},
                         Camera{{3.0f, -1.0f, 2.0f}, {0.5f, 0.2f, -0.1f}, {0, 0, 1}, 60.0f}}) {
    const Camera out = OrbitCamera(c).camera();
    expectNear(out.eye, c.eye);
    expectNear(out.target, c.target);
    expectNear(out.up, glm::normalize(c.up));
    EXPECT_EQ(out.fovYDegrees, c.fovYDegrees);
  }
}

TEST(OrbitCamera, OrbitKeepsTheDistanceAndMovesTheEyeToTheRight) {
  const Camera start;
  OrbitCamera cam(start);
  glm::vec3 f, r, u;
  cameraBasis(start, f, r, u);
  cam.orbit(0.01f, 0.0f);
  const Camera moved = cam.camera();
  EXPECT_NEAR(glm::length(moved.eye - moved.target), glm::length(start.eye - start.target), 1e-5f);
  EXPECT_GT(glm::dot(moved.eye - start.eye, r), 0.0f);  // towards the camera's right
  expectNear(moved.target, start.target);
  cam.orbit(2.0f * 3.14159265f - 0.01f, 0.0f);  // a full turn in total
  expectNear(cam.camera().eye, start.eye, 1e-4f);
  cam.orbit(0.0f, 0.2f);
  EXPECT_GT(cam.camera().eye.y, start.eye.y);  // positive dy rises
}

TEST(OrbitCamera, PitchStopsShortOfThePole) {
  OrbitCamera cam;
  cam.orbit(0.0f, 10.0f);
  EXPECT_FLOAT_EQ(cam.pitch(), OrbitCamera::kMaxPitch);
  const Camera c = cam.camera();
  glm::vec3 f, r, u;
  cameraBasis(c, f, r, u);
  EXPECT_GT(glm::length(glm::cross(f, c.up)), 0.01f);  // still a well-defined frame
  cam.orbit(0.0f, -20.0f);
  EXPECT_FLOAT_EQ(cam.pitch(), -OrbitCamera::kMaxPitch);
}

TEST(OrbitCamera, DollyScalesTheDistanceAlongTheViewDirection) {
  const Camera start;
  OrbitCamera cam(start);
  cam.dolly(0.5f);
  const Camera c = cam.camera();
  expectNear(c.eye - c.target, 0.5f * (start.eye - start.target));
  cam.dolly(0.0f);   // ignored
  cam.dolly(-2.0f);  // ignored
  EXPECT_NEAR(cam.distance(), 0.5f * glm::length(start.eye - start.target), 1e-5f);
  cam.dolly(1e-12f);
  EXPECT_GE(cam.distance(), 1e-3f);
}

TEST(OrbitCamera, PanMovesEyeAndTargetTogetherInTheViewPlane) {
  const Camera start;
  OrbitCamera cam(start);
  cam.pan(0.1f, -0.05f);
  const Camera c = cam.camera();
  glm::vec3 f, r, u;
  cameraBasis(start, f, r, u);
  const glm::vec3 shift = c.target - start.target;
  expectNear(c.eye - start.eye, shift);
  EXPECT_NEAR(glm::dot(shift, f), 0.0f, 1e-5f);
  const float visibleHeight = 2.0f * glm::length(start.eye - start.target) * tanHalfFov(start);
  EXPECT_NEAR(glm::dot(shift, r), 0.1f * visibleHeight, 1e-4f);
  EXPECT_NEAR(glm::dot(shift, u), -0.05f * visibleHeight, 1e-4f);
}

}  // namespace
}  // namespace eddy
