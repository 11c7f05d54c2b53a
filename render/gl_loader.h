// Loads every GL entry point through glad for the context current on this thread; the renderer calls GL only
// through what this loaded. Call again after making another context current (OSMesa and GLFW resolve
// differently).
#pragma once

#include <string>

namespace eddy {

using GlProc = void (*)();
using GlProcLoader = GlProc (*)(const char* name);

// Loads the functions with `loader` (OSMesaGetProcAddress, glfwGetProcAddress, ...) and checks that the
// current context is at least OpenGL 3.3 core; throws GlUnavailableError otherwise. Returns the GL_VERSION
// string.
std::string loadGlFunctions(GlProcLoader loader);

}  // namespace eddy
