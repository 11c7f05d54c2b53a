// Compiling and linking GLSL programs through glad, with the driver's log in the exception on failure.
// Needs a current context with functions loaded (loadGlFunctions).
#pragma once

#include <string>

namespace eddy {

// Returns the program id (the caller deletes it with glDeleteProgram). Throws std::runtime_error naming
// `name` and carrying the compile or link log.
unsigned buildProgram(const std::string& vertexSource, const std::string& fragmentSource,
                      const std::string& name);

// `source` with `insert` placed right after its first line (the #version line, which must stay first).
std::string afterVersionLine(const std::string& source, const std::string& insert);

}  // namespace eddy
