// Errors that cross module boundaries. InputError is the user's fault (bad file, field or value: exit code
// 2); anything else that escapes is an internal error (exit code 1).
#pragma once

#include <stdexcept>
#include <string>

namespace eddy {

class InputError : public std::runtime_error {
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

// "file: field: message" with empty parts left out.
std::string describe(const std::string& file, const std::string& field, const std::string& message);

}  // namespace eddy
