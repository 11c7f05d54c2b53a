#include "engine/scene.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/error.h"
#include "engine/json_input.h"

namespace eddy {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string range(double min, double max, const std::string& unit) {
  return "[" + num(min) + ", " + num(max) + "]" + (unit.empty() ? "" : " " + unit);
}

}  // namespace

FieldReader::FieldReader(const nlohmann::json& object, std::string file, std::string prefix)
    : object_(object), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (!object_.is_object()) throw InputError(describe(file_, prefix_, "expected a JSON object"));
}

const nlohmann::json* FieldReader::get(const std::string& key, bool required) {
  known_.insert(key);
  auto it = object_.find(key);
  if (it == object_.end()) {
    if (required) throw InputError(describe(file_, field(key), "is required"));
    return nullptr;
  }
  return &*it;
}

const nlohmann::json* FieldReader::raw(const std::string& key) {
  return get(key, false);
}

double FieldReader::number(const std::string& key, double min, double max, std::optional<double> def,
                           const std::string& unit) {
  const nlohmann::json* v = get(key, !def);
  if (!v) return *def;
  if (!v->is_number()) {
    throw InputError(describe(file_, field(key),
                              "expected a number in " + range(min, max, unit) + ", got " + excerpt(*v)));
  }
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    throw InputError(
        describe(file_, field(key), num(x) + " is out of range; allowed " + range(min, max, unit)));
  }
  return x;
}

int FieldReader::integer(const std::string& key, int min, int max, std::optional<int> def) {
  const nlohmann::json* v = get(key, !def);
  if (!v) return *def;
  if (!v->is_number_integer()) {
    throw InputError(describe(file_, field(key),
                              "expected an integer in " + range(min, max, "") + ", got " + excerpt(*v)));
  }
  // Unsigned values above 2^63 would wrap as long long; anything above INT_MAX is out of range anyway.
  const bool huge = v->is_number_unsigned() && v->get<std::uint64_t>() > std::uint64_t(INT_MAX);
  const long long x = huge ? 0 : v->get<long long>();
  if (huge || x < min || x > max) {
    throw InputError(
        describe(file_, field(key), excerpt(*v) + " is out of range; allowed " + range(min, max, "")));
  }
  return int(x);
}

bool FieldReader::boolean(const std::string& key, std::optional<bool> def) {
  const nlohmann::json* v = get(key, !def);
  if (!v) return *def;
  if (!v->is_boolean())
    throw InputError(describe(file_, field(key), "expected true or false, got " + excerpt(*v)));
  return v->get<bool>();
}

glm::vec3 FieldReader::vec3(const std::string& key, double min, double max, std::optional<glm::vec3> def,
                            const std::string& unit) {
  const nlohmann::json* v = get(key, !def);
  if (!v) return *def;
  if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
      !(*v)[2].is_number()) {
    throw InputError(describe(file_, field(key), "expected [x, y, z] numbers, got " + excerpt(*v)));
  }
  glm::vec3 r;
  for (int i = 0; i < 3; ++i) {
    const double x = (*v)[std::size_t(i)].get<double>();
    if (!std::isfinite(x) || x < min || x > max) {
      throw InputError(describe(file_, field(key),
                                "component " + std::to_string(i) + " = " + num(x) +
                                    " is out of range; allowed " + range(min, max, unit)));
    }
    r[i] = float(x);
  }
  return r;
}

std::string FieldReader::text(const std::string& key, const std::vector<std::string>& choices,
                              std::optional<std::string> def) {
  const nlohmann::json* v = get(key, !def);
  if (!v) return *def;
  std::string known;
  for (const auto& c : choices) known += (known.empty() ? "" : ", ") + c;
  if (!v->is_string()) throw InputError(describe(file_, field(key), "expected a string, got " + excerpt(*v)));
  const std::string s = v->get<std::string>();
  if (choices.empty()) return s;
  for (const auto& c : choices) {
    if (c == s) return s;
  }
  throw InputError(describe(file_, field(key), excerpt(*v) + " is not one of: " + known));
}

void FieldReader::finish() const {
  for (const auto& [key, value] : object_.items()) {
    if (!known_.count(key)) {
      std::string known;
      for (const auto& k : known_) known += (known.empty() ? "" : ", ") + k;
      throw InputError(describe(file_, field(key), "unknown field; known fields here: " + known));
    }
  }
}

SceneFile parseScene(const std::string& text, const std::string& path) {
  const nlohmann::json j = parseJson(text, path);
  FieldReader r(j, path, "");
  SceneFile s;
  s.path = path;
  s.version = r.integer("version", kSceneVersion, kSceneVersion, kSceneVersion);
  s.name = r.text("name", {}, std::string());
  s.description = r.text("description", {}, std::string());
  if (auto* p = r.raw("parameters")) {
    if (!p->is_object()) throw InputError(describe(path, "parameters", "expected an object of name: value"));
    s.parameters = *p;
  }
  if (auto* e = r.raw("emitters")) {
    if (!e->is_array()) throw InputError(describe(path, "emitters", "expected an array of emitter objects"));
    s.emitters = *e;
  }
  if (auto* o = r.raw("operations")) {
    if (!o->is_array())
      throw InputError(describe(path, "operations", "expected an array of operation objects"));
    s.operations = *o;
  }
  if (auto* c = r.raw("camera")) {
    if (!c->is_object()) throw InputError(describe(path, "camera", "expected an object"));
    s.camera = *c;
  }
  if (auto* c = r.raw("render")) {
    if (!c->is_object()) throw InputError(describe(path, "render", "expected an object"));
    s.render = *c;
  }
  if (auto* o = r.raw("outputs")) {
    if (!o->is_object()) throw InputError(describe(path, "outputs", "expected an object"));
    s.outputs = *o;
  }
  if (auto* b = r.raw("bodies")) {
    if (!b->is_array()) throw InputError(describe(path, "bodies", "expected an array of body objects"));
    s.bodies = *b;
  }
  r.finish();
  return s;
}

SceneFile loadSceneFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(describe(path, "", "is a directory, not a scene file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(describe(path, "", "cannot open scene file (does it exist?)"));
  // Read in chunks up to the cap, so that /dev/zero or a huge file is refused without reading it all.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, std::size_t(in.gcount()));
    if (text.size() > kMaxSceneBytes) {
      throw InputError(
          describe(path, "", "scene file is larger than " + std::to_string(kMaxSceneBytes >> 20) + " MiB"));
    }
  }
  if (in.bad()) throw InputError(describe(path, "", "cannot read scene file"));
  return parseScene(text, path);
}

nlohmann::json toJson(const SceneFile& s) {
  nlohmann::json j;
  j["version"] = s.version;
  if (!s.name.empty()) j["name"] = s.name;
  if (!s.description.empty()) j["description"] = s.description;
  j["parameters"] = s.parameters;
  j["emitters"] = s.emitters;
  j["operations"] = s.operations;
  j["camera"] = s.camera;
  j["render"] = s.render;
  if (!s.outputs.empty()) j["outputs"] = s.outputs;
  if (!s.bodies.empty()) j["bodies"] = s.bodies;
  return j;
}

Camera readCamera(const nlohmann::json& object, const std::string& file) {
  Camera c;
  FieldReader r(object, file, "camera");
  c.eye = r.vec3("eye", -1e4, 1e4, c.eye, "m");
  c.target = r.vec3("target", -1e4, 1e4, c.target, "m");
  c.up = r.vec3("up", -1.0, 1.0, c.up);
  c.fovYDegrees = float(r.number("fov_y", 5.0, 150.0, c.fovYDegrees, "degrees"));
  r.finish();
  if (glm::length(c.eye - c.target) < 1e-6f) {
    throw InputError(describe(file, "camera.eye", "must differ from camera.target"));
  }
  if (glm::length(c.up) < 1e-6f) throw InputError(describe(file, "camera.up", "must not be zero"));
  return c;
}

nlohmann::json toJson(const Camera& c) {
  return {{"eye", {c.eye.x, c.eye.y, c.eye.z}},
          {"target", {c.target.x, c.target.y, c.target.z}},
          {"up", {c.up.x, c.up.y, c.up.z}},
          {"fov_y", c.fovYDegrees}};
}

}  // namespace eddy
