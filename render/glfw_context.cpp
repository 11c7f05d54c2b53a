#include "render/glfw_context.h"

#include <cstdlib>

// glad first: GLFW then skips its own GL header (GLFW_INCLUDE_NONE makes that explicit).
#include <glad/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace eddy {
namespace {

// GLFW reports errors through a callback; keep the last one so exceptions can quote it.
thread_local std::string g_lastError;

void onGlfwError(int code, const char* description) {
  g_lastError = "GLFW error " + std::to_string(code) + ": " + (description ? description : "?");
}

GLFWwindow* openWindow(const GlfwContext::Options& o, int major, int minor) {
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, major);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, minor);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, o.visible ? GLFW_TRUE : GLFW_FALSE);
  // Captures read the back buffer; keep it single-sampled so glReadPixels sees exactly what is shown.
  glfwWindowHint(GLFW_SAMPLES, 0);
  return glfwCreateWindow(o.width, o.height, o.title.c_str(), nullptr, nullptr);
}

}  // namespace

std::unique_ptr<GlfwContext> GlfwContext::create(const Options& options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384) {
    throw GlUnavailableError("window size " + std::to_string(options.width) + "x" +
                             std::to_string(options.height) + " is outside [1, 16384]");
  }
  glfwSetErrorCallback(onGlfwError);
  g_lastError.clear();
  if (!glfwInit()) {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    const bool noDisplay = (!display || !*display) && (!wayland || !*wayland);
    throw GlUnavailableError(std::string(noDisplay ? "no display: DISPLAY is not set, so no window can open"
                                                   : "no display: cannot connect to the display '" +
                                                         std::string(display ? display : "") + "'") +
                             (g_lastError.empty() ? "" : " (" + g_lastError + ")") +
                             ". For headless frames use `eddy run SCENE.json` or `eddy render SCENE.json "
                             "--out FILE.png`, or start "
                             "the demo under `xvfb-run -a -s \"-screen 0 1280x720x24\"`.");
  }
  std::unique_ptr<GlfwContext> ctx(new GlfwContext());
  ctx->window_ = openWindow(options, 4, 5);
  if (!ctx->window_) ctx->window_ = openWindow(options, 3, 3);
  if (!ctx->window_) {
    const std::string why = g_lastError;
    glfwTerminate();
    throw GlUnavailableError(
        "cannot create a " + std::to_string(options.width) + "x" + std::to_string(options.height) +
        " window with an OpenGL 4.5 or 3.3 core context" + (why.empty() ? "" : ": " + why));
  }
  glfwMakeContextCurrent(ctx->window_);
  glfwSwapInterval(options.vsync ? 1 : 0);
  try {
    ctx->version_ = loadGlFunctions(procLoader());
  } catch (...) {
    glfwDestroyWindow(ctx->window_);
    ctx->window_ = nullptr;
    glfwTerminate();
    throw;
  }
  return ctx;
}

GlfwContext::~GlfwContext() {
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

bool GlfwContext::shouldClose() const {
  return glfwWindowShouldClose(window_) != 0;
}
void GlfwContext::requestClose() {
  glfwSetWindowShouldClose(window_, GLFW_TRUE);
}
void GlfwContext::pollEvents() {
  glfwPollEvents();
}
void GlfwContext::swapBuffers() {
  glfwSwapBuffers(window_);
}
void GlfwContext::framebufferSize(int& width, int& height) const {
  glfwGetFramebufferSize(window_, &width, &height);
}
void GlfwContext::setTitle(const std::string& title) {
  glfwSetWindowTitle(window_, title.c_str());
}
double GlfwContext::time() {
  return glfwGetTime();
}
GlProcLoader GlfwContext::procLoader() {
  return reinterpret_cast<GlProcLoader>(&glfwGetProcAddress);
}

}  // namespace eddy
