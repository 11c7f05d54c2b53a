#include "engine/json_input.h"

#include <vector>

#include "engine/error.h"

namespace eddy {
namespace {

// Builds the document like nlohmann's own DOM parser, but keeps the path to the value being read (for
// messages) and stops at kMaxJsonDepth. Callbacks never throw: a problem is recorded and parsing stops.
class BoundedBuilder {
 public:
  using json = nlohmann::json;
  enum class Problem { None, Syntax, TooDeep, Overflow };

  json root;
  Problem problem = Problem::None;
  std::size_t position = 0;
  std::string message, path;

  bool null() { return add(nullptr); }
  bool boolean(bool v) { return add(v); }
  bool number_integer(json::number_integer_t v) { return add(v); }
  bool number_unsigned(json::number_unsigned_t v) { return add(v); }
  bool number_float(json::number_float_t v, const json::string_t&) { return add(v); }
  bool string(json::string_t& v) { return add(std::move(v)); }
  bool binary(json::binary_t& v) { return add(json::binary(std::move(v))); }
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(json::string_t& k) {
    stack_.back().key = std::move(k);
    return true;
  }
  bool parse_error(std::size_t pos, const std::string& lastToken, const nlohmann::detail::exception& ex) {
    position = pos;
    path = currentPath();
    if (ex.id == 406) {  // out_of_range.406: a number that overflows a double
      problem = Problem::Overflow;
      message = excerpt(lastToken) + " is too large: not a finite number";
    } else {
      problem = Problem::Syntax;
      message = excerpt(ex.what(), 200);
    }
    return false;
  }

 private:
  struct Frame {
    json* value;
    std::string key;  // objects: the key of the member being read
  };

  json* place(json&& v) {
    if (stack_.empty()) {
      root = std::move(v);
      return &root;
    }
    Frame& top = stack_.back();
    if (top.value->is_array()) {
      top.value->push_back(std::move(v));
      return &top.value->back();
    }
    json& slot = (*top.value)[top.key];
    slot = std::move(v);
    return &slot;
  }
  bool add(json&& v) {
    place(std::move(v));
    return true;
  }
  bool open(json&& container) {
    if (int(stack_.size()) >= kMaxJsonDepth) {
      problem = Problem::TooDeep;
      path = currentPath();
      message = "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels of arrays and objects";
      return false;
    }
    json* p = place(std::move(container));
    stack_.push_back({p, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }
  // "a.b[2].c" for the value being read now: each open array's last element holds the next open
  // container, while the innermost array's value being read is not in it yet.
  std::string currentPath() const {
    std::string p;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      if (f.value->is_array()) {
        p += "[" + std::to_string(f.value->size() - (i + 1 < stack_.size() ? 1 : 0)) + "]";
      } else {
        p += (p.empty() ? "" : ".") + f.key;
      }
    }
    return p;
  }

  std::vector<Frame> stack_;
};

std::string join(const std::string& prefix, const std::string& path) {
  if (prefix.empty()) return path;
  if (path.empty()) return prefix;
  return path[0] == '[' ? prefix + path : prefix + "." + path;
}

std::string lineAndColumn(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

std::optional<nlohmann::json> parse(const std::string& text, const std::string& source,
                                    const std::string& fieldPrefix, bool syntaxThrows) {
  BoundedBuilder b;
  if (nlohmann::json::sax_parse(text, &b)) return std::move(b.root);
  switch (b.problem) {
    case BoundedBuilder::Problem::TooDeep:
      throw InputError(describe(source, join(fieldPrefix, b.path), b.message));
    case BoundedBuilder::Problem::Overflow:
      throw InputError(describe(source, join(fieldPrefix, b.path),
                                b.message + " (at " + lineAndColumn(text, b.position) + ")"));
    case BoundedBuilder::Problem::None:
    case BoundedBuilder::Problem::Syntax:
      break;
  }
  if (!syntaxThrows) return std::nullopt;
  throw InputError(describe(source, fieldPrefix,
                            "malformed JSON at " + lineAndColumn(text, b.position) + ": " + b.message));
}

}  // namespace

nlohmann::json parseJson(const std::string& text, const std::string& source, const std::string& fieldPrefix) {
  return *parse(text, source, fieldPrefix, true);
}

std::optional<nlohmann::json> parseJsonIfJson(const std::string& text, const std::string& source,
                                              const std::string& fieldPrefix) {
  return parse(text, source, fieldPrefix, false);
}

}  // namespace eddy
