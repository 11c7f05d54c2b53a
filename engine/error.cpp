#include "engine/error.h"

#include <nlohmann/json.hpp>

namespace eddy {

std::string excerpt(const std::string& text, std::size_t limit) {
  if (text.size() <= limit) return text;
  std::size_t cut = limit;
  // Never split a UTF-8 sequence: back off over continuation bytes (10xxxxxx).
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return text.substr(0, cut) + "... (" + std::to_string(text.size()) + " bytes)";
}

std::string excerpt(const nlohmann::json& value) {
  // Values reach here only from parsed input, whose nesting depth the parser bounds (engine/json_input.h),
  // so dump's recursion is bounded too.
  return excerpt(value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

std::string describe(const std::string& file, const std::string& field, const std::string& message) {
  std::string s;
  if (!file.empty()) s += excerpt(file, 1024) + ": ";
  if (!field.empty()) s += "field '" + excerpt(field) + "': ";
  return s + message;
}

}  // namespace eddy
