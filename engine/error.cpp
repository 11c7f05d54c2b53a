#include "engine/error.h"

namespace eddy {

std::string describe(const std::string& file, const std::string& field, const std::string& message) {
  std::string s;
  if (!file.empty()) s += file + ": ";
  if (!field.empty()) s += "field '" + field + "': ";
  return s + message;
}

}  // namespace eddy
