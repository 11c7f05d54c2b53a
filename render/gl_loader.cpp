#include "render/gl_loader.h"

#include <glad/gl.h>

#include "render/gl_unavailable_error.h"

namespace eddy {

std::string loadGlFunctions(GlProcLoader loader) {
  // glad's loader type is the same function-pointer shape; the cast only renames it.
  const int version = gladLoadGL(reinterpret_cast<GLADloadfunc>(loader));
  if (version == 0)
    throw GlUnavailableError("OpenGL: glad could not load any GL functions for the current context");
  const int major = GLAD_VERSION_MAJOR(version), minor = GLAD_VERSION_MINOR(version);
  // Some loaders return non-null for unknown names, so the version is the only reliable capability check.
  if (major * 10 + minor < 33)
    throw GlUnavailableError("OpenGL 3.3 core or newer is required, the current context offers " +
                             std::to_string(major) + "." + std::to_string(minor));
  const auto* text = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return text ? std::string(text) : std::to_string(major) + "." + std::to_string(minor);
}

}  // namespace eddy
