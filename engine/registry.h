// Registry: the named choices of one setting (velocity solvers, distance-fill schedules, cores) as one table
// of names and what each name makes, so that the list of names (for parameter declarations, --help and
// error messages) can never disagree with what can be built.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/error.h"

namespace eddy {

// Named values: an enum or any copyable type.
template <class Value>
class Choices {
 public:
  struct Entry {
    std::string name;
    Value value;
  };
  // `field` is what an unknown name is reported against, e.g. "velocity.core".
  Choices(std::string field, std::vector<Entry> entries)
      : field_(std::move(field)), entries_(std::move(entries)) {}

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Entry& e : entries_) out.push_back(e.name);
    return out;
  }
  bool contains(const std::string& name) const { return find(name) != nullptr; }
  // Throws InputError naming the field and listing the known names.
  const Value& operator[](const std::string& name) const {
    if (const Entry* e = find(name)) return e->value;
    std::string known;
    for (const Entry& e : entries_) known += (known.empty() ? "" : ", ") + e.name;
    throw InputError(describe("", field_, "unknown value '" + excerpt(name) + "'; known: " + known));
  }
  const std::string& nameOf(const Value& value) const {
    for (const Entry& e : entries_)
      if (e.value == value) return e.name;
    throw std::logic_error("Choices::nameOf: a value without a name in " + field_);
  }

 private:
  const Entry* find(const std::string& name) const {
    for (const Entry& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }
  std::string field_;
  std::vector<Entry> entries_;
};

// Named factories of one interface.
template <class Product>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Product>()>;
  Registry(std::string field, std::vector<typename Choices<Factory>::Entry> entries)
      : choices_(std::move(field), std::move(entries)) {}

  std::vector<std::string> names() const { return choices_.names(); }
  bool contains(const std::string& name) const { return choices_.contains(name); }
  std::unique_ptr<Product> make(const std::string& name) const { return choices_[name](); }

 private:
  Choices<Factory> choices_;
};

}  // namespace eddy
