// Errors that cross module boundaries, and the exit codes the apps map them to:
//   InputError       exit 2: the user's input is bad (a file, field, option or value; a limit exceeded).
//   OutputError      exit 1: a file could not be written (the message names it).
//   SimulationError  exit 1: the simulation went bad (NonFiniteError, UnstableError).
//   anything else    exit 1: an internal error.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace eddy {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message, std::vector<std::string> parameters = {})
      : std::runtime_error(message), parameters_(std::move(parameters)) {}
  // Declared parameters whose values led to the error (e.g. grid.spacing and grid.max_points for a grid
  // that is too large), so that a caller who knows where each value came from can say so.
  const std::vector<std::string>& parameters() const { return parameters_; }

 private:
  std::vector<std::string> parameters_;
};

// A file could not be created or written (disk full, a directory in the way, no permission).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation went bad (exit code 1); the message names the stage, the step and the quantity.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation produced a non-finite value.
class NonFiniteError : public SimulationError {
 public:
  using SimulationError::SimulationError;
};

// A health check failed: energy growing in an inviscid run, negative kinetic energy, a collapsing time step.
class UnstableError : public SimulationError {
 public:
  using SimulationError::SimulationError;
};

// Longest piece of a user's value or name that an error message quotes.
inline constexpr std::size_t kExcerptLength = 80;

// `text` cut to at most `limit` bytes (on a UTF-8 boundary), with "... (N bytes)" when cut.
std::string excerpt(const std::string& text, std::size_t limit = kExcerptLength);
// A JSON value as compact JSON text, cut the same way (invalid UTF-8 replaced, never throws on it).
std::string excerpt(const nlohmann::json& value);

// "file: field: message" with empty parts left out; the field is cut with excerpt(), the file name at
// 1024 bytes (longer names cannot be opened anyway).
std::string describe(const std::string& file, const std::string& field, const std::string& message);

}  // namespace eddy
