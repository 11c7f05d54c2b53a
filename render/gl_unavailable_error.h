// GlUnavailableError: no usable OpenGL (no context, too old a version, or a size the driver refuses).
// The message says what was asked for and what failed.
#pragma once

#include <stdexcept>

namespace eddy {

class GlUnavailableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace eddy
