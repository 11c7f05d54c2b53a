// Fuzz target: one --set KEY=VALUE assignment against every declared simulation parameter.
#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/parameters.h"
#include "sim/world.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace eddy;
  static ParameterSet params = [] {
    ParameterSet p;
    World::declareParameters(p);
    return p;
  }();
  params.resetToDefaults();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    params.assign(text);
    const auto eq = text.find('=');
    params.describeValues({text.substr(0, eq)});
    params.toJson().dump();
  } catch (const InputError&) {
  }
  return 0;
}
