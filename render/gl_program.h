// Small GL helpers shared by the raymarcher and the overlays: compiling and linking GLSL programs through
// glad, with the driver's log in the exception on failure. Needs a current context with functions loaded
// (loadGlFunctions).
#pragma once

#include <string>

#include "engine/uniform_grid.h"

namespace eddy {

// Uploads a grid's floats into the bound-to-be `texture` as a GL_R32F 3D texture (x fastest, then y, then z
// is GL's width/height/depth order: no reshuffle). Reallocates storage only when `shape` differs from
// `allocated`, which it then updates; otherwise it overwrites in place (glTexSubImage3D).
void uploadR32F3D(unsigned texture, const GridShape& shape, const float* data, GridShape& allocated);

// Returns the program id (the caller deletes it with glDeleteProgram). Throws std::runtime_error naming
// `name` and carrying the compile or link log.
unsigned buildProgram(const std::string& vertexSource, const std::string& fragmentSource,
                      const std::string& name);

// `source` with `insert` placed right after its first line (the #version line, which must stay first).
std::string afterVersionLine(const std::string& source, const std::string& insert);

}  // namespace eddy
