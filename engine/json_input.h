// JSON from users (scene files, --set values) parsed with bounds: nesting deeper than kMaxJsonDepth is
// refused while parsing (so nothing downstream recurses without limit: copies, dumps, error messages), and a
// number too large for a double is an error naming the field it is in, not an internal error.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace eddy {

// Deepest nesting of arrays and objects accepted; scene files use at most 4 levels.
inline constexpr int kMaxJsonDepth = 32;

// Parses `text`. Throws InputError naming `source`, the field (prefixed by `fieldPrefix`) and, for malformed
// text, the line and column.
nlohmann::json parseJson(const std::string& text, const std::string& source,
                         const std::string& fieldPrefix = "");

// Like parseJson, but text that is not JSON at all gives nullopt (a --set value may be a bare word); a
// value that is JSON but too deep or holds an overflowing number still throws InputError.
std::optional<nlohmann::json> parseJsonIfJson(const std::string& text, const std::string& source,
                                              const std::string& fieldPrefix = "");

}  // namespace eddy
