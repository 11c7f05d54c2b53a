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

// The simulation produced a non-finite value; the message names the stage and step.
class NonFiniteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "file: field: message" with empty parts left out.
std::string describe(const std::string& file, const std::string& field, const std::string& message);

}  // namespace eddy
