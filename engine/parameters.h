// Declared parameters: every number a user can change is declared once, with its name, group, default,
// range, unit and description. The same declarations drive the scene loader ("parameters" object), the CLI's
// `--set key=value` and the demo's generated panels. Values are read by name; the simulation copies what it
// needs into a plain struct once per step, so an edit takes effect on the next step.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

namespace eddy {

enum class ParameterType { Real, Integer, Bool, Choice, Vec3 };

struct ParameterSpec {
  std::string name;   // "group.key", e.g. "time.dt"
  std::string group;  // the part before the first dot
  ParameterType type = ParameterType::Real;
  double minimum = 0.0;  // inclusive range for Real, Integer and each Vec3 component
  double maximum = 0.0;
  std::string unit;                  // "s", "m", "kg/m^3", "" for dimensionless
  std::string description;           // one sentence; the UI shows it as a tooltip
  std::vector<std::string> choices;  // for Choice
  // Default value (the unused members stay zero/empty).
  double defaultReal = 0.0;
  glm::vec3 defaultVec{0.0f};
  std::string defaultChoice;
};

class ParameterSet {
 public:
  // Declarations. The default must lie in range; declaring a name twice is a programming error (throws).
  void declareReal(const std::string& name, double def, double min, double max, const std::string& unit,
                   const std::string& description);
  void declareInt(const std::string& name, std::int64_t def, std::int64_t min, std::int64_t max,
                  const std::string& unit, const std::string& description);
  void declareBool(const std::string& name, bool def, const std::string& description);
  void declareChoice(const std::string& name, const std::string& def, std::vector<std::string> choices,
                     const std::string& description);
  void declareVec3(const std::string& name, glm::vec3 def, double min, double max, const std::string& unit,
                   const std::string& description);

  bool has(const std::string& name) const { return index_.count(name) != 0; }
  const std::vector<ParameterSpec>& specs() const { return specs_; }
  const ParameterSpec& spec(const std::string& name) const;

  // Typed reads; asking for an undeclared name or the wrong type is a programming error (throws logic_error).
  double real(const std::string& name) const;
  std::int64_t integer(const std::string& name) const;
  bool flag(const std::string& name) const;
  const std::string& choice(const std::string& name) const;
  glm::vec3 vec3(const std::string& name) const;

  // Writes, validated against the declaration. `source` names where the value came from (a file, "--set")
  // and appears in the error: InputError("falling-drop.json: field 'parameters.time.dt': 5 is out of range
  // [1e-05, 0.1] s").
  void set(const std::string& name, const nlohmann::json& value, const std::string& source = "");
  void setReal(const std::string& name, double v) { setNumber(name, v, ""); }
  void setChoice(const std::string& name, const std::string& v);
  void setVec3(const std::string& name, glm::vec3 v);
  // "key=value" as given to --set; the value is parsed as JSON when it parses, else taken as a string.
  void assign(const std::string& assignment, const std::string& source = "--set");
  // Every value of a JSON object; unknown keys are errors that list the declared names of the group.
  void setAll(const nlohmann::json& object, const std::string& source, const std::string& fieldPrefix);
  // Has the value been set by the user (scene file or --set), rather than left at its default?
  bool isSet(const std::string& name) const;
  // Where the value came from: the scene file, "--set key=value", or "" for the default.
  std::string origin(const std::string& name) const;
  // "grid.spacing = 0.0001 m (from --set grid.spacing=0.0001), grid.max_points = 33554432 points (default)"
  // for error messages; undeclared names are skipped.
  std::string describeValues(const std::vector<std::string>& names) const;
  // Changes the default (and the value, if the user has not set it). For defaults that depend on the scene.
  void setDefault(const std::string& name, double v);

  nlohmann::json toJson() const;  // every value, by name
  void resetToDefaults();

 private:
  struct Value {
    double real = 0.0;
    glm::vec3 vec{0.0f};
    std::string text;
    bool userSet = false;
    std::string origin;  // the source given to set(), when userSet
  };
  std::size_t declare(ParameterSpec spec);
  std::size_t find(const std::string& name, ParameterType type) const;
  void setNumber(const std::string& name, double v, const std::string& source);

  std::vector<ParameterSpec> specs_;
  std::vector<Value> values_;
  std::unordered_map<std::string, std::size_t> index_;
};

std::string toString(ParameterType type);

}  // namespace eddy
