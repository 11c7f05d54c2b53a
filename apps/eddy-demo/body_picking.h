// The geometry of picking and dragging bodies in the demo's 3D view: pure math (no ImGui, no GL), so tests
// check it without a window. Pixels are the window's, as ImGui reports the mouse: origin at the top-left,
// y down, the picture filling the whole `viewport`; rays are the raymarcher's pixel rays
// (render/camera_math.h): direction = forward + ndc.x * right * tan(fov/2) * aspect + ndc.y * up *
// tan(fov/2).
#pragma once

#include <optional>
#include <span>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/frame_view.h"
#include "sim/bodies/shapes.h"

namespace eddy {

struct Ray {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f, 0.0f, -1.0f};  // unit length
};

// The camera's ray through window pixel `pixel` of a `viewport` (width, height) pixels picture.
Ray pixelRay(const Camera& camera, const glm::vec2& pixel, const glm::vec2& viewport);
// Where world point `x` appears in that picture (window pixels); nullopt behind the eye.
std::optional<glm::vec2> projectToPixel(const Camera& camera, const glm::vec3& x, const glm::vec2& viewport);

// Distance along `ray` to the first point of the sphere (0 when the origin is inside); nullopt: a miss.
std::optional<float> raySphere(const Ray& ray, const glm::vec3& center, float radius);

// Radius of a sphere about the body's position that holds it: render/bodies.h's, or for a shape that has
// none there (other than the plane) the half-extents' length.
float pickRadius(const BodyView& body);

// Distance along `ray` to the surface of `body`: the ray-bounding-sphere test first, then sphere-tracing the
// body's own signed distance (ShapeGeometry::distance) through that sphere, so a click into a container's
// open cavity or past a box's corner does not count. `geometry`: the body's shape as the World has it
// (Body::geometry); null takes it from the view, which suffices for the analytic shapes (a shape the view
// does not describe in full is then hit at its bounding sphere). 0 when the origin is inside the solid;
// nullopt: a miss (and always for the plane, which has no bounding sphere).
std::optional<float> rayBody(const Ray& ray, const BodyView& body, const ShapeGeometry* geometry = nullptr);

// The index of the nearest body `ray` hits, or -1 when it hits none. `geometry[i]`, where given, is body i's
// shape (see rayBody).
int pickBody(const Ray& ray, std::span<const BodyView> bodies, std::span<const ShapeGeometry> geometry = {});

// The drag plane: through `point`, facing the camera (its normal is the view direction), so a drag moves a
// body at constant depth and one pixel of mouse motion is 2 z tan(fov/2) / height metres at depth z.
struct DragPlane {
  glm::vec3 point{0.0f};
  glm::vec3 normal{0.0f, 0.0f, 1.0f};
};
DragPlane dragPlane(const Camera& camera, const glm::vec3& point);
// Where `ray` meets the plane; nullopt when it runs parallel to it or meets it behind the origin.
std::optional<glm::vec3> intersect(const Ray& ray, const DragPlane& plane);

// The velocity a drag gives a body: displacement / wall time between drag events, smoothed exponentially
// (time constant `timeConstant` seconds) and clamped to `maxSpeed` in magnitude.
class DragVelocity {
 public:
  DragVelocity() = default;  // 20 m/s, 0.05 s
  DragVelocity(float maxSpeed, float timeConstant) : maxSpeed_(maxSpeed), timeConstant_(timeConstant) {}
  // One drag event: the body moved by `displacement` (m) over `seconds` of wall time since the last one.
  // Events with no time between them (seconds <= 0) leave the estimate as it is. Returns the new estimate.
  glm::vec3 update(const glm::vec3& displacement, float seconds);
  glm::vec3 value() const { return velocity_; }
  void reset() { velocity_ = glm::vec3(0.0f); }

 private:
  float maxSpeed_ = 20.0f, timeConstant_ = 0.05f;
  glm::vec3 velocity_{0.0f};
};

}  // namespace eddy
