// GlfwContext: one on-screen window with an OpenGL core context (4.5, else 3.3), for the interactive demo.
// The only component that includes GLFW; headless tools never link it (library eddy_render_window).
// Creating one initialises GLFW, opens the window, makes its context current on the calling thread and loads
// the GL functions through glad. Use it from that thread only (GLFW requires the main thread for events).
#pragma once

#include <memory>
#include <string>

#include "render/gl_loader.h"
#include "render/gl_unavailable_error.h"

struct GLFWwindow;  // GLFW's opaque window

namespace eddy {

class GlfwContext {
 public:
  struct Options {
    int width = 1280, height = 720;  // window size in screen coordinates, each in [1, 16384]
    std::string title = "Eddy";
    bool visible = true;  // false: a hidden window (still renders into its back buffer)
    bool vsync = true;    // false: glfwSwapInterval(0), frames as fast as the GPU goes
  };

  // Throws GlUnavailableError when there is no display (the message says so and points to `eddy run` /
  // `eddy render` for headless frames), or when no GL 4.5 / 3.3 core context can be created (naming what was
  // tried and GLFW's own error).
  static std::unique_ptr<GlfwContext> create(const Options& options);
  ~GlfwContext();  // destroys the window and terminates GLFW
  GlfwContext(const GlfwContext&) = delete;
  GlfwContext& operator=(const GlfwContext&) = delete;

  GLFWwindow* window() const { return window_; }  // for ImGui's GLFW backend
  bool shouldClose() const;
  void requestClose();
  void pollEvents();
  void swapBuffers();
  // The framebuffer (pixels, not screen coordinates) as it is now; differs from the window size on HiDPI.
  void framebufferSize(int& width, int& height) const;
  void setTitle(const std::string& title);
  const std::string& glVersion() const { return version_; }
  // Seconds since GLFW was initialised.
  static double time();
  // GLFW's loader, as loadGlFunctions takes it (call again after making another context current).
  static GlProcLoader procLoader();

 private:
  GlfwContext() = default;
  GLFWwindow* window_ = nullptr;
  std::string version_;
};

}  // namespace eddy
