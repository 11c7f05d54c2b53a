// Scene files: JSON with a version field. The engine parses the file and checks the top level; each feature
// (parameters, emitters, camera, render settings) reads its own object through a FieldReader, which checks
// types and ranges and rejects unknown keys, so every error names the file, the field and what is allowed.
//
//   { "version": 1, "name": "...", "description": "...",
//     "parameters": { "time.dt": 0.01, ... },         // ParameterSet names
//     "emitters": [ { "type": "density_ball", ... } ], // read by sim/emitters (initial particles)
//     "operations": [ { "type": "emit", ... } ],        // read by sim/particle_ops (every step)
//     "camera": { "eye": [..], "target": [..], "up": [..], "fov_y": 45 },
//     "render": { ... } }                              // read by the app that renders
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "engine/frame_view.h"

namespace eddy {

inline constexpr int kSceneVersion = 1;
// Largest scene file read (the shipped scenes are a few KB).
inline constexpr std::size_t kMaxSceneBytes = std::size_t(16) << 20;

class FieldReader {
 public:
  // `object` must be a JSON object (else InputError naming `prefix`).
  FieldReader(const nlohmann::json& object, std::string file, std::string prefix);

  double number(const std::string& key, double min, double max, std::optional<double> def = std::nullopt,
                const std::string& unit = "");
  int integer(const std::string& key, int min, int max, std::optional<int> def = std::nullopt);
  bool boolean(const std::string& key, std::optional<bool> def = std::nullopt);
  glm::vec3 vec3(const std::string& key, double min, double max, std::optional<glm::vec3> def = std::nullopt,
                 const std::string& unit = "");
  std::string text(const std::string& key, const std::vector<std::string>& choices,
                   std::optional<std::string> def = std::nullopt);
  const nlohmann::json* raw(const std::string& key);  // marks the key known; nullptr when absent
  bool has(const std::string& key) const { return object_.contains(key); }
  // Throws InputError on the first key that no read asked for, listing the keys that are known.
  void finish() const;

  const std::string& file() const { return file_; }
  std::string field(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  const nlohmann::json* get(const std::string& key, bool required);

  const nlohmann::json& object_;
  std::string file_, prefix_;
  std::set<std::string> known_;
};

struct SceneFile {
  std::string path;
  int version = kSceneVersion;
  std::string name, description;
  nlohmann::json parameters = nlohmann::json::object();
  nlohmann::json emitters = nlohmann::json::array();
  nlohmann::json operations = nlohmann::json::array();
  nlohmann::json camera = nlohmann::json::object();
  nlohmann::json render = nlohmann::json::object();
  nlohmann::json outputs = nlohmann::json::object();  // exports of `eddy run` (apps/eddy/exports.h)
  nlohmann::json bodies = nlohmann::json::array();    // solid walls the fluid meets (sim/bodies/walls.h)
};

// Reads and checks the top level. Throws InputError for a missing file, a file over kMaxSceneBytes,
// malformed JSON (with line and column), nesting deeper than kMaxJsonDepth, a number that overflows a double
// (naming its field), an unknown top-level key, a wrong version or a field of the wrong type.
SceneFile loadSceneFile(const std::string& path);
SceneFile parseScene(const std::string& text, const std::string& path);
nlohmann::json toJson(const SceneFile& scene);

Camera readCamera(const nlohmann::json& object, const std::string& file);
nlohmann::json toJson(const Camera& camera);

}  // namespace eddy
