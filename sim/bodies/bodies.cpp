#include "sim/bodies/bodies.h"

#include <algorithm>
#include <cmath>

#include <map>
#include <memory>
#include <utility>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/bodies/mesh.h"
#include "sim/bodies/body_heat.h"

namespace eddy {

BodyView Body::view() const {
  BodyView v;
  v.shape = geometry.shape;
  v.position = position;
  v.orientation = orientation;
  v.size = geometry.size;
  v.thickness = geometry.thickness;
  v.velocity = velocity;
  v.angularVelocity = angularVelocity;
  v.color = color;
  if (geometry.shape == BodyShape::Mesh && geometry.mesh) {
    v.sdf = &geometry.mesh->grid();
    v.sdfId = geometry.mesh->id();
  }
  return v;
}

namespace {

constexpr double kSizeMax = 1e3;  // m

// Meshes already read for this scene, by resolved path and scale: bodies of the same mesh share one.
using MeshCache = std::map<std::pair<std::string, float>, std::shared_ptr<const MeshSdf>>;

Body readBody(FieldReader& r, BodyShape shape, const std::string& prefix, MeshCache& meshes) {
  Body b;
  b.geometry.shape = shape;
  b.name = r.text("name", {}, std::string(shapeName(shape)));
  b.position = r.vec3("position", -1e4, 1e4, glm::vec3(0.0f), "m");
  const glm::vec3 deg = r.vec3("rotation", -3600.0, 3600.0, glm::vec3(0.0f), "degrees");
  const glm::vec3 rad = glm::radians(deg);
  b.orientation = glm::angleAxis(rad.z, glm::vec3(0, 0, 1)) * glm::angleAxis(rad.y, glm::vec3(0, 1, 0)) *
                  glm::angleAxis(rad.x, glm::vec3(1, 0, 0));
  const float scale = float(r.number("scale", 1e-6, 1e6, 1.0));
  const auto positive = [&](const std::string& key) {
    // Sizes are read with an open lower bound: zero and negative sizes are refused by name.
    const double v = r.number(key, -kSizeMax, kSizeMax, std::nullopt, "m");
    if (!(v > 0.0)) throw InputError(describe(r.file(), r.field(key), "must be > 0 m (allowed (0, 1000])"));
    return float(v);
  };
  const auto positiveVec = [&](const std::string& key) {
    const glm::vec3 v = r.vec3(key, -kSizeMax, kSizeMax, std::nullopt, "m");
    if (!(v.x > 0.0f && v.y > 0.0f && v.z > 0.0f))
      throw InputError(describe(r.file(), r.field(key), "every component must be > 0 m (allowed (0, 1000])"));
    return v;
  };
  switch (shape) {
    case BodyShape::Sphere:
      b.geometry.size = glm::vec3(positive("radius"));
      break;
    case BodyShape::Box:
      b.geometry.size = positiveVec("half_extents");
      break;
    case BodyShape::Capsule:
    case BodyShape::Cylinder: {
      const float radius = positive("radius");
      b.geometry.size = glm::vec3(radius, positive("half_length"), radius);
      break;
    }
    case BodyShape::OpenBox:
    case BodyShape::Tank:
      b.geometry.size = positiveVec("half_extents");
      b.geometry.thickness = positive("thickness");
      break;
    case BodyShape::Bowl: {
      const float radius = positive("radius");
      b.geometry.size = glm::vec3(radius);
      b.geometry.thickness = positive("thickness");
      break;
    }
    case BodyShape::Mesh: {
      const std::string field = r.field("file");
      const std::string name = r.text("file", {});
      const std::string path = resolveMeshPath(name, r.file(), field);
      std::shared_ptr<const MeshSdf>& mesh = meshes[{path, scale}];
      if (!mesh) mesh = loadMeshSdf(path, scale, r.file(), field);
      b.geometry.mesh = mesh;
      break;
    }
    case BodyShape::Plane:
      break;
  }
  b.geometry.size *= scale;
  b.geometry.thickness *= scale;
  if (shape == BodyShape::Mesh) b.geometry.size = b.geometry.bounds();  // the mesh is scaled already
  b.color = r.vec3("color", 0.0, 1.0, b.color);
  b.temperature = readSurfaceTemperature(r);
  if (r.has("heat_capacity")) {
    if (!(b.temperature > 0.0))
      throw InputError(describe(r.file(), prefix + ".heat_capacity", "needs the body's temperature"));
    b.heatCapacity = r.number("heat_capacity", 1.0, 1e5, std::nullopt, "J/(kg K)");
  }
  const std::string motion = r.text("motion", {"static", "kinematic", "dynamic"}, std::string("static"));
  // A body that stores heat has a mass: its density (a dynamic body reads it below).
  if (b.heatCapacity > 0.0 && motion != "dynamic")
    b.density = r.number("density", 1e-3, 1e5, std::nullopt, "kg/m^3");
  if (motion == "kinematic") {
    b.motion = BodyMotion::Kinematic;
    if (const nlohmann::json* keys = r.raw("keyframes")) {
      if (r.has("velocity") || r.has("angular_velocity"))
        throw InputError(describe(r.file(), prefix + ".keyframes",
                                  "replaces velocity and angular_velocity: give one or the other"));
      if (!keys->is_array() || keys->size() < 2 || keys->size() > 10000)
        throw InputError(
            describe(r.file(), prefix + ".keyframes", "expected an array of 2 to 10000 keyframes"));
      for (std::size_t k = 0; k < keys->size(); ++k) {
        const std::string field = prefix + ".keyframes[" + std::to_string(k) + "]";
        FieldReader kr((*keys)[k], r.file(), field);
        Keyframe key;
        key.time = kr.number("time", 0.0, 1e6, std::nullopt, "s");
        key.position = kr.vec3("position", -1e4, 1e4, std::nullopt, "m");
        const glm::vec3 kd = glm::radians(kr.vec3("rotation", -3600.0, 3600.0, glm::vec3(0.0f), "degrees"));
        key.orientation = glm::angleAxis(kd.z, glm::vec3(0, 0, 1)) *
                          glm::angleAxis(kd.y, glm::vec3(0, 1, 0)) * glm::angleAxis(kd.x, glm::vec3(1, 0, 0));
        kr.finish();
        if (!b.keyframes.empty() && !(key.time > b.keyframes.back().time))
          throw InputError(describe(r.file(), field + ".time",
                                    "must be later than the previous keyframe's (" +
                                        std::to_string(b.keyframes.back().time) + " s)"));
        b.keyframes.push_back(key);
      }
      b.followKeyframes(0.0);
    }
    b.velocity = r.vec3("velocity", -1e3, 1e3, b.velocity, "m/s");
    b.angularVelocity = r.vec3("angular_velocity", -1e3, 1e3, b.angularVelocity, "rad/s");
  } else if (motion == "dynamic") {
    b.motion = BodyMotion::Dynamic;
    if (shape == BodyShape::OpenBox || shape == BodyShape::Bowl || shape == BodyShape::Tank)
      throw InputError(describe(r.file(), prefix + ".motion",
                                "a container is static or kinematic (allowed for open_box, bowl, tank: "
                                "static, kinematic)"));
    b.density = r.number("density", 1e-3, 1e5, std::nullopt, "kg/m^3");
    b.velocity = r.vec3("velocity", -1e3, 1e3, glm::vec3(0.0f), "m/s");
    b.angularVelocity = r.vec3("angular_velocity", -1e3, 1e3, glm::vec3(0.0f), "rad/s");
    b.restitution = float(r.number("restitution", 0.0, 1.0, 0.3));
    b.friction = float(r.number("friction", 0.0, 10.0, 0.5));
  }
  return b;
}

}  // namespace

void Body::followKeyframes(double t) {
  if (keyframes.empty()) return;
  const auto next = std::upper_bound(keyframes.begin(), keyframes.end(), t,
                                     [](double time, const Keyframe& k) { return time < k.time; });
  if (next == keyframes.begin() || next == keyframes.end()) {
    const Keyframe& k = next == keyframes.begin() ? keyframes.front() : keyframes.back();
    position = k.position;
    orientation = k.orientation;
    velocity = glm::vec3(0.0f);
    angularVelocity = glm::vec3(0.0f);
    return;
  }
  const Keyframe& a = *(next - 1);
  const Keyframe& b = *next;
  const double span = b.time - a.time;
  const float f = float((t - a.time) / span);
  position = a.position + f * (b.position - a.position);
  orientation = glm::normalize(glm::slerp(a.orientation, b.orientation, f));
  velocity = (b.position - a.position) / float(span);
  // The segment's constant spin: the turn from a to b (the shorter way, as slerp takes it) over its span.
  glm::quat turn = b.orientation * glm::conjugate(a.orientation);
  if (turn.w < 0.0f) turn = -turn;
  const float angle = 2.0f * std::acos(std::clamp(turn.w, -1.0f, 1.0f));
  const glm::vec3 axis(turn.x, turn.y, turn.z);
  const float len = glm::length(axis);
  angularVelocity = len > 1e-9f ? axis / len * (angle / float(span)) : glm::vec3(0.0f);
}

SceneBodies readBodies(const nlohmann::json& bodies, const std::string& file) {
  if (!bodies.is_array()) throw InputError(describe(file, "bodies", "expected an array of body objects"));
  SceneBodies out;
  MeshCache meshes;
  for (std::size_t n = 0; n < bodies.size(); ++n) {
    const std::string prefix = "bodies[" + std::to_string(n) + "]";
    FieldReader r(bodies[n], file, prefix);
    const std::string type = r.text("type", shapeNames());
    if (type == "plane") {
      if (out.plane) {
        throw InputError(describe(file, prefix,
                                  "a second plane: one wall per scene (two would need an infinite series of "
                                  "images)"));
      }
      out.plane = readPlane(r, prefix);
    } else {
      BodyShape shape = BodyShape::Sphere;
      for (std::size_t s = 0; s < shapeNames().size(); ++s)
        if (shapeNames()[s] == type) shape = BodyShape(s);
      out.bodies.push_back(readBody(r, shape, prefix, meshes));
    }
    r.finish();
  }
  return out;
}

}  // namespace eddy
