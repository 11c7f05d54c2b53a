#include "engine/parameters.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/json_input.h"

namespace eddy {
namespace {

std::string formatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string rangeText(const ParameterSpec& s) {
  std::string r = "[" + formatNumber(s.minimum) + ", " + formatNumber(s.maximum) + "]";
  if (!s.unit.empty()) r += " " + s.unit;
  return r;
}

}  // namespace

std::string toString(ParameterType type) {
  switch (type) {
    case ParameterType::Real:
      return "real";
    case ParameterType::Integer:
      return "integer";
    case ParameterType::Bool:
      return "bool";
    case ParameterType::Choice:
      return "choice";
    case ParameterType::Vec3:
      return "vec3";
  }
  return "?";
}

std::size_t ParameterSet::declare(ParameterSpec spec) {
  if (index_.count(spec.name)) throw std::logic_error("parameter declared twice: " + spec.name);
  const auto dot = spec.name.find('.');
  spec.group = dot == std::string::npos ? "general" : spec.name.substr(0, dot);
  const std::size_t n = specs_.size();
  index_[spec.name] = n;
  Value v;
  v.real = spec.defaultReal;
  v.vec = spec.defaultVec;
  v.text = spec.defaultChoice;
  specs_.push_back(std::move(spec));
  values_.push_back(v);
  return n;
}

void ParameterSet::declareReal(const std::string& name, double def, double min, double max,
                               const std::string& unit, const std::string& description) {
  if (!(def >= min && def <= max)) throw std::logic_error("default out of range for " + name);
  ParameterSpec s;
  s.name = name;
  s.type = ParameterType::Real;
  s.minimum = min;
  s.maximum = max;
  s.unit = unit;
  s.description = description;
  s.defaultReal = def;
  declare(std::move(s));
}

void ParameterSet::declareInt(const std::string& name, std::int64_t def, std::int64_t min, std::int64_t max,
                              const std::string& unit, const std::string& description) {
  if (!(def >= min && def <= max)) throw std::logic_error("default out of range for " + name);
  ParameterSpec s;
  s.name = name;
  s.type = ParameterType::Integer;
  s.minimum = double(min);
  s.maximum = double(max);
  s.unit = unit;
  s.description = description;
  s.defaultReal = double(def);
  declare(std::move(s));
}

void ParameterSet::declareBool(const std::string& name, bool def, const std::string& description) {
  ParameterSpec s;
  s.name = name;
  s.type = ParameterType::Bool;
  s.maximum = 1.0;
  s.description = description;
  s.defaultReal = def ? 1.0 : 0.0;
  declare(std::move(s));
}

void ParameterSet::declareChoice(const std::string& name, const std::string& def,
                                 std::vector<std::string> choices, const std::string& description) {
  ParameterSpec s;
  s.name = name;
  s.type = ParameterType::Choice;
  s.description = description;
  s.choices = std::move(choices);
  s.defaultChoice = def;
  bool found = false;
  for (const auto& c : s.choices) found = found || c == def;
  if (!found) throw std::logic_error("default not among the choices for " + name);
  declare(std::move(s));
}

void ParameterSet::declareVec3(const std::string& name, glm::vec3 def, double min, double max,
                               const std::string& unit, const std::string& description) {
  for (int i = 0; i < 3; ++i) {
    if (!(def[i] >= min && def[i] <= max)) throw std::logic_error("default out of range for " + name);
  }
  ParameterSpec s;
  s.name = name;
  s.type = ParameterType::Vec3;
  s.minimum = min;
  s.maximum = max;
  s.unit = unit;
  s.description = description;
  s.defaultVec = def;
  declare(std::move(s));
}

const ParameterSpec& ParameterSet::spec(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) throw std::logic_error("undeclared parameter: " + name);
  return specs_[it->second];
}

std::size_t ParameterSet::find(const std::string& name, ParameterType type) const {
  auto it = index_.find(name);
  if (it == index_.end()) throw std::logic_error("undeclared parameter: " + name);
  if (specs_[it->second].type != type) {
    throw std::logic_error("parameter " + name + " is a " + toString(specs_[it->second].type) + ", read as " +
                           toString(type));
  }
  return it->second;
}

double ParameterSet::real(const std::string& name) const {
  return values_[find(name, ParameterType::Real)].real;
}
std::int64_t ParameterSet::integer(const std::string& name) const {
  return std::int64_t(values_[find(name, ParameterType::Integer)].real);
}
bool ParameterSet::flag(const std::string& name) const {
  return values_[find(name, ParameterType::Bool)].real != 0.0;
}
const std::string& ParameterSet::choice(const std::string& name) const {
  return values_[find(name, ParameterType::Choice)].text;
}
glm::vec3 ParameterSet::vec3(const std::string& name) const {
  return values_[find(name, ParameterType::Vec3)].vec;
}
bool ParameterSet::isSet(const std::string& name) const {
  return values_[index_.at(name)].userSet;
}

void ParameterSet::setNumber(const std::string& name, double v, const std::string& source) {
  auto it = index_.find(name);
  if (it == index_.end()) throw InputError(describe(source, name, "unknown parameter"));
  const ParameterSpec& s = specs_[it->second];
  if (!std::isfinite(v)) throw InputError(describe(source, name, "value must be a finite number"));
  if (s.type == ParameterType::Integer && v != std::floor(v)) {
    throw InputError(describe(source, name, formatNumber(v) + " is not an integer; allowed " + rangeText(s)));
  }
  if (v < s.minimum || v > s.maximum) {
    throw InputError(describe(source, name, formatNumber(v) + " is out of range; allowed " + rangeText(s)));
  }
  values_[it->second].real = v;
  values_[it->second].userSet = true;
  values_[it->second].origin = source;
}

void ParameterSet::setChoice(const std::string& name, const std::string& v) {
  find(name, ParameterType::Choice);
  set(name, nlohmann::json(v), "");
}

void ParameterSet::setVec3(const std::string& name, glm::vec3 v) {
  nlohmann::json j = {v.x, v.y, v.z};
  set(name, j, "");
}

void ParameterSet::set(const std::string& name, const nlohmann::json& value, const std::string& source) {
  auto it = index_.find(name);
  if (it == index_.end()) {
    std::string known;
    for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
    throw InputError(describe(source, name, "unknown parameter; declared parameters are: " + known));
  }
  const ParameterSpec& s = specs_[it->second];
  Value& val = values_[it->second];
  switch (s.type) {
    case ParameterType::Real:
    case ParameterType::Integer:
      if (!value.is_number()) {
        throw InputError(
            describe(source, name, "expected a number in " + rangeText(s) + ", got " + excerpt(value)));
      }
      setNumber(name, value.get<double>(), source);
      return;
    case ParameterType::Bool:
      // true, false, or exactly the integers 0 and 1 (compared without narrowing: 4294967297 is not 1).
      if (value.is_boolean()) {
        val.real = value.get<bool>() ? 1.0 : 0.0;
      } else if (value.is_number_unsigned() && value.get<std::uint64_t>() <= 1) {
        val.real = double(value.get<std::uint64_t>());
      } else if (value.is_number_integer() && !value.is_number_unsigned() && value.get<std::int64_t>() >= 0 &&
                 value.get<std::int64_t>() <= 1) {
        val.real = double(value.get<std::int64_t>());
      } else {
        throw InputError(describe(source, name, "expected true or false (or 0 or 1), got " + excerpt(value)));
      }
      val.userSet = true;
      val.origin = source;
      return;
    case ParameterType::Choice: {
      std::string known;
      for (const auto& c : s.choices) known += (known.empty() ? "" : ", ") + c;
      if (value.is_string()) {
        for (const auto& c : s.choices) {
          if (c == value.get<std::string>()) {
            val.text = c;
            val.userSet = true;
            val.origin = source;
            return;
          }
        }
      }
      throw InputError(describe(source, name, excerpt(value) + " is not one of: " + known));
    }
    case ParameterType::Vec3: {
      if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() ||
          !value[2].is_number()) {
        throw InputError(describe(source, name, "expected [x, y, z] with each in " + rangeText(s)));
      }
      glm::vec3 v;
      for (int i = 0; i < 3; ++i) {
        const double c = value[std::size_t(i)].get<double>();
        if (!std::isfinite(c) || c < s.minimum || c > s.maximum) {
          throw InputError(describe(source, name,
                                    "component " + std::to_string(i) + " = " + formatNumber(c) +
                                        " is out of range; allowed " + rangeText(s)));
        }
        v[i] = float(c);
      }
      val.vec = v;
      val.userSet = true;
      val.origin = source;
      return;
    }
  }
}

void ParameterSet::assign(const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError(describe(source, "", "expected key=value, got '" + excerpt(assignment) + "'"));
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (!has(key)) set(key, nullptr, source);  // the unknown-parameter error, before parsing the value
  std::optional<nlohmann::json> value = parseJsonIfJson(text, source, key);
  if (!value) value = text;  // a bare word such as a solver name
  set(key, *value, source + " " + excerpt(assignment));
}

void ParameterSet::setAll(const nlohmann::json& object, const std::string& source,
                          const std::string& fieldPrefix) {
  if (!object.is_object()) {
    throw InputError(describe(source, fieldPrefix, "expected an object of parameter names to values"));
  }
  for (const auto& [key, value] : object.items()) {
    if (!has(key)) {
      std::string known;
      for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
      throw InputError(describe(source, fieldPrefix + "." + key, "unknown parameter; declared: " + known));
    }
    try {
      set(key, value, "");
      values_[index_.at(key)].origin = source;
    } catch (const InputError& e) {
      // Re-issue with the file and full field path.
      std::string msg = e.what();
      const std::string prefix = "field '" + key + "': ";
      if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
      throw InputError(describe(source, fieldPrefix + "." + key, msg));
    }
  }
}

void ParameterSet::setDefault(const std::string& name, double v) {
  const std::size_t n = index_.at(name);
  specs_[n].defaultReal = v;
  if (!values_[n].userSet) values_[n].real = v;
}

std::string ParameterSet::origin(const std::string& name) const {
  const Value& v = values_[index_.at(name)];
  return v.userSet ? v.origin : std::string();
}

std::string ParameterSet::describeValues(const std::vector<std::string>& names) const {
  std::string text;
  for (const std::string& name : names) {
    if (!has(name)) continue;
    const ParameterSpec& s = spec(name);
    const Value& v = values_[index_.at(name)];
    std::string value;
    switch (s.type) {
      case ParameterType::Real:
        value = formatNumber(v.real);
        break;
      case ParameterType::Integer:
        value = std::to_string(std::int64_t(v.real));
        break;
      case ParameterType::Bool:
        value = v.real != 0.0 ? "true" : "false";
        break;
      case ParameterType::Choice:
        value = v.text;
        break;
      case ParameterType::Vec3:
        value =
            "[" + formatNumber(v.vec.x) + ", " + formatNumber(v.vec.y) + ", " + formatNumber(v.vec.z) + "]";
        break;
    }
    if (!s.unit.empty()) value += " " + s.unit;
    const std::string from = !v.userSet ? "default" : v.origin.empty() ? "set" : "from " + v.origin;
    text += (text.empty() ? "" : ", ") + name + " = " + value + " (" + from + ")";
  }
  return text;
}

nlohmann::json ParameterSet::toJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t n = 0; n < specs_.size(); ++n) {
    const auto& s = specs_[n];
    const auto& v = values_[n];
    switch (s.type) {
      case ParameterType::Real:
        j[s.name] = v.real;
        break;
      case ParameterType::Integer:
        j[s.name] = std::int64_t(v.real);
        break;
      case ParameterType::Bool:
        j[s.name] = v.real != 0.0;
        break;
      case ParameterType::Choice:
        j[s.name] = v.text;
        break;
      case ParameterType::Vec3:
        j[s.name] = {v.vec.x, v.vec.y, v.vec.z};
        break;
    }
  }
  return j;
}

void ParameterSet::resetToDefaults() {
  for (std::size_t n = 0; n < specs_.size(); ++n) {
    values_[n].real = specs_[n].defaultReal;
    values_[n].vec = specs_[n].defaultVec;
    values_[n].text = specs_[n].defaultChoice;
    values_[n].userSet = false;
    values_[n].origin.clear();
  }
}

}  // namespace eddy
