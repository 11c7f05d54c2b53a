// The scene's solid bodies: a shape (sim/bodies/shapes.h) placed by position, orientation and scale, and
// how it moves. From the scene's "bodies" array (the plane is the one body kept apart, sim/bodies/walls.h):
//   {"type": "sphere" | "box" | "capsule" | "cylinder" | "open_box" | "bowl" | "tank" | "mesh",
//    "name": "..", "position": [..] (m), "rotation": [..] (degrees about x, then y, then z),
//    "scale": 1, the shape's dimensions (below), "color": [..] (linear RGB),
//    "motion": "static" | "kinematic" | "dynamic",
//    kinematic: "velocity": [..] (m/s), "angular_velocity": [..] (rad/s), both constant; or "keyframes":
//      [{"time": t (s), "position": [..], "rotation": [..]}, ..] (at least two, times increasing): the pose
//      is interpolated between them (positions linearly, orientations by slerp) and held after the last,
//      and the fluid sees each segment's velocity and spin;
//    dynamic: "density" (kg/m^3), "velocity": [..] (its centroid's) and "angular_velocity": [..] (rad/s;
//    initial values),
//    "restitution" (0..1) and "friction" (Coulomb's coefficient, 0..10) at contacts with the ground}
// Dimensions: sphere "radius"; box "half_extents"; capsule and cylinder "radius" and "half_length" (along
// the body's y); open_box and tank "half_extents" of the cavity and "thickness" of the walls; bowl "radius"
// (inner) and "thickness"; mesh "file": a closed triangle mesh in Wavefront OBJ (sim/bodies/mesh.h), its
// name relative to the scene file's directory first, then to the current directory; "scale" multiplies its
// vertices (the body's origin is the OBJ's origin).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "sim/bodies/shapes.h"
#include "sim/bodies/walls.h"

namespace eddy {

enum class BodyMotion { Static, Kinematic, Dynamic };

// A kinematic body's pose at a time.
struct Keyframe {
  double time = 0.0;  // s
  glm::vec3 position{0.0f};
  glm::quat orientation{1.0f, 0.0f, 0.0f, 0.0f};
};

struct Body {
  std::string name;
  ShapeGeometry geometry;  // already scaled
  glm::vec3 position{0.0f};
  glm::quat orientation{1.0f, 0.0f, 0.0f, 0.0f};
  BodyMotion motion = BodyMotion::Static;
  glm::vec3 velocity{0.0f};         // m/s, of the origin
  glm::vec3 angularVelocity{0.0f};  // rad/s
  double density = 1000.0;          // kg/m^3 (dynamic bodies)
  float restitution = 0.3f;
  float friction = 0.5f;     // Coulomb's coefficient against the ground plane
  double temperature = 0.0;  // K (absolute): the surface is held there and conducts heat; 0 = adiabatic
  // J/(kg K): the body's specific heat, so that the heat it gives the fluid cools it (its mass is density
  // times volume; it stays isothermal inside); 0 = a thermostat, held at `temperature`.
  double heatCapacity = 0.0;
  glm::vec3 color{0.55f, 0.5f, 0.45f};
  std::vector<Keyframe> keyframes;  // a kinematic body's path (empty: constant velocity and spin)
  // The flow a dynamic body sits in, at its centroid: the vortons' (with the plane's images) and the free
  // stream's, without the bodies' own sources. Sampled at the end of every step; the last two samples
  // give the fluid's acceleration there. time < 0: not sampled yet.
  struct FlowSample {
    double time = -1.0;
    glm::vec3 velocity{0.0f};
    glm::mat3 gradient{0.0f};  // column b = du/dx_b
  };
  FlowSample flow, flowBefore;

  glm::vec3 toLocal(const glm::vec3& x) const { return glm::conjugate(orientation) * (x - position); }
  glm::vec3 toWorld(const glm::vec3& p) const { return position + orientation * p; }
  // Signed distance of world point x from the surface, positive in the fluid (m).
  float distance(const glm::vec3& x) const { return geometry.distance(toLocal(x)); }
  glm::vec3 normal(const glm::vec3& x, float h) const { return orientation * geometry.normal(toLocal(x), h); }
  // Velocity of the body's material at world point x.
  glm::vec3 pointVelocity(const glm::vec3& x) const {
    return velocity + glm::cross(angularVelocity, x - position);
  }
  double mass() const { return density * geometry.volume(); }
  // A keyframed body's pose at time t, with the velocity and spin of the segment that holds t (zero
  // before the first key and after the last).
  void followKeyframes(double t);
  BodyView view() const;
};

struct SceneBodies {
  std::optional<Plane> plane;
  std::vector<Body> bodies;
};

// Reads the scene's "bodies"; throws InputError naming the file and "bodies[i].field" for an unknown type or
// motion, a zero or negative size, a thickness the shape cannot have, a second plane, or a mesh file that is
// missing, unreadable, malformed or not closed ("bodies[i].file").
SceneBodies readBodies(const nlohmann::json& bodies, const std::string& file);

}  // namespace eddy
