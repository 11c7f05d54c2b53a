#include "apps/eddy-demo/body_picking.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "render/bodies.h"
#include "render/camera_math.h"
#include "sim/bodies/shapes.h"

namespace eddy {

Ray pixelRay(const Camera& camera, const glm::vec2& pixel, const glm::vec2& viewport) {
  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const float w = std::max(viewport.x, 1.0f), h = std::max(viewport.y, 1.0f);
  const float t = tanHalfFov(camera), aspect = w / h;
  // The raymarcher's ndc (gl_FragCoord / resolution * 2 - 1) has y up; the window's pixels have y down.
  const float nx = pixel.x / w * 2.0f - 1.0f, ny = 1.0f - pixel.y / h * 2.0f;
  Ray r;
  r.origin = camera.eye;
  r.direction = glm::normalize(forward + nx * t * aspect * right + ny * t * up);
  return r;
}

std::optional<glm::vec2> projectToPixel(const Camera& camera, const glm::vec3& x, const glm::vec2& viewport) {
  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const glm::vec3 rel = x - camera.eye;
  const float z = glm::dot(rel, forward);
  if (!(z > 1e-6f)) return std::nullopt;
  const float w = std::max(viewport.x, 1.0f), h = std::max(viewport.y, 1.0f);
  const float t = tanHalfFov(camera), aspect = w / h;
  const float nx = glm::dot(rel, right) / (z * t * aspect), ny = glm::dot(rel, up) / (z * t);
  return glm::vec2((nx + 1.0f) * 0.5f * w, (1.0f - ny) * 0.5f * h);
}

std::optional<float> raySphere(const Ray& ray, const glm::vec3& center, float radius) {
  if (!(radius > 0.0f)) return std::nullopt;
  const glm::vec3 oc = ray.origin - center;
  const float b = glm::dot(oc, ray.direction);
  const float c = glm::dot(oc, oc) - radius * radius;
  if (c <= 0.0f) return 0.0f;  // inside
  const float disc = b * b - c;
  if (disc < 0.0f || b > 0.0f) return std::nullopt;  // passes by, or the sphere is behind
  return -b - std::sqrt(disc);
}

float pickRadius(const BodyView& body) {
  if (body.shape == BodyShape::Plane) return 0.0f;
  const float r = bodyBoundingRadius(body);
  return r > 0.0f ? r : glm::length(glm::abs(body.size));
}

std::optional<float> rayBody(const Ray& ray, const BodyView& body, const ShapeGeometry* geometry) {
  const float radius = pickRadius(body);
  const std::optional<float> enter = raySphere(ray, body.position, radius);
  if (!enter) return std::nullopt;
  // The far side of the bounding sphere: the trace needs to go no further.
  const glm::vec3 oc = ray.origin - body.position;
  const float b = glm::dot(oc, ray.direction);
  const float exit = -b + std::sqrt(std::max(b * b - (glm::dot(oc, oc) - radius * radius), 0.0f));
  ShapeGeometry g;
  if (geometry) {
    g = *geometry;
  } else {
    switch (body.shape) {
      case BodyShape::Sphere:
      case BodyShape::Box:
      case BodyShape::Capsule:
      case BodyShape::Cylinder:
      case BodyShape::OpenBox:
      case BodyShape::Bowl:
      case BodyShape::Tank:
        break;
      default:
        return enter;  // described by more than the view holds (a mesh's lattice): its bounding sphere
    }
    g.shape = body.shape;
    g.size = body.size;
    g.thickness = body.thickness;
  }
  const glm::quat toLocal = glm::conjugate(body.orientation);
  const float epsilon = 1e-4f * std::max(radius, 1e-3f);
  float t = *enter;
  for (int i = 0; i < 256 && t <= exit; ++i) {
    const float d = g.distance(toLocal * (ray.origin + t * ray.direction - body.position));
    if (d < epsilon) return t;
    t += d;
  }
  return std::nullopt;
}

int pickBody(const Ray& ray, std::span<const BodyView> bodies, std::span<const ShapeGeometry> geometry) {
  int best = -1;
  float nearest = INFINITY;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const std::optional<float> t = rayBody(ray, bodies[i], i < geometry.size() ? &geometry[i] : nullptr);
    if (t && *t < nearest) {
      nearest = *t;
      best = int(i);
    }
  }
  return best;
}

DragPlane dragPlane(const Camera& camera, const glm::vec3& point) {
  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  return {point, forward};
}

std::optional<glm::vec3> intersect(const Ray& ray, const DragPlane& plane) {
  const float denom = glm::dot(ray.direction, plane.normal);
  if (std::abs(denom) < 1e-6f) return std::nullopt;
  const float t = glm::dot(plane.point - ray.origin, plane.normal) / denom;
  if (!(t >= 0.0f) || !std::isfinite(t)) return std::nullopt;
  return ray.origin + t * ray.direction;
}

glm::vec3 DragVelocity::update(const glm::vec3& displacement, float seconds) {
  if (!(seconds > 0.0f) || !std::isfinite(seconds)) return velocity_;
  glm::vec3 v = displacement / seconds;
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) return velocity_;
  const float raw = glm::length(v);
  if (raw > maxSpeed_) v *= maxSpeed_ / raw;  // one jerk of the mouse does not dominate the average
  const float blend = timeConstant_ > 0.0f ? 1.0f - std::exp(-seconds / timeConstant_) : 1.0f;
  velocity_ += blend * (v - velocity_);
  const float speed = glm::length(velocity_);
  if (speed > maxSpeed_) velocity_ *= maxSpeed_ / speed;
  return velocity_;
}

}  // namespace eddy
