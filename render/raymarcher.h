// Raymarcher: draws a FrameView's liquid surface (sphere tracing its SDF) with sky and ground into the
// currently bound framebuffer. Context-agnostic: it calls GL only through glad, so an OSMesa context and a
// GLFW window drive the same shader. Construct, upload and draw with the same GL context current (functions
// loaded by loadGlFunctions); destroy it while that context is still current.
#pragma once

#include <algorithm>
#include <array>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/frame_view.h"
#include "engine/uniform_grid.h"
#include "render/overlays.h"
#include "render/render_settings.h"

namespace eddy {

class Raymarcher {
 public:
  // Compiles the embedded shaders (the default shaded variant now, other views and switches on first use);
  // throws std::runtime_error with the compiler log if they fail.
  Raymarcher();
  ~Raymarcher();
  Raymarcher(const Raymarcher&) = delete;
  Raymarcher& operator=(const Raymarcher&) = delete;

  // Copies frame.sdf into the 3D texture (reallocated only when the grid shape changes) and finds the box
  // around the surface that rays are traced in. A null or empty SDF, hasSurface == false, or no value below
  // two cells leaves only sky and ground to draw. Cost: one scan and one copy of the grid.
  // Also fills a texture of the lattice gradients around the surface (normals) and measures the field's
  // Lipschitz bound there (the step scale). Overlay data is left as it was.
  void uploadSdf(const FrameView& frame);
  // uploadSdf plus what the enabled overlays of `settings` need (points, slice field, arrows, bounds). Call
  // again when the overlay toggles change, or the new overlays have no data yet.
  void upload(const FrameView& frame, const RenderSettings& settings);

  // Draws one frame into viewport (0, 0, width, height) of the bound framebuffer; aspect is width/height:
  // the raymarched scene, then the overlays that settings enables and upload() supplied.
  // Does not wait for the GPU; read back (or swap) to finish.
  void draw(const Camera& camera, const RenderSettings& settings, int width, int height);

  bool hasSurface() const { return hasSurface_; }
  // The Lipschitz bound the last upload measured (>= 1), and the one a frame with `settings` steps by.
  float measuredLipschitz() const { return measuredLipschitz_; }
  float lipschitz(const RenderSettings& s) const {
    return s.lipschitz > 0.0f ? std::max(s.lipschitz, 1e-3f) : measuredLipschitz_;
  }
  // Colour-map ranges of the last draw's overlays (for labels: the colour bar has no text).
  const OverlayInfo& overlayInfo() const { return overlays_->info(); }

 private:
  struct Program;  // one compiled shader variant and its uniform locations
  // Shader passes (EDDY_PASS): everything in one, or the shaded view split into background and liquid pixels.
  static constexpr int kAllPass = 0, kBackgroundPass = 1, kLiquidPass = 2;
  // The variant for a view, a pass and the switches that remove shader work (compiled in, see raymarch.frag).
  const Program& program(const RenderSettings& settings, int pass);
  // Pixel rectangle [x0, x1) x [y0, y1) (GL's bottom-up rows) that holds the traced box's image; false when
  // it is off screen. The whole frame when the box reaches behind the eye.
  bool screenRectangle(const Camera& camera, int width, int height, int& x0, int& y0, int& x1, int& y1) const;
  void drawScene(const Camera& camera, const RenderSettings& settings, int width, int height);
  void uploadGradients(const UniformGrid<float>& grid, glm::ivec3 lo, glm::ivec3 hi);
  void drawPass(const Program& program, const Camera& camera, const RenderSettings& settings, int width,
                int height);

  std::array<std::unique_ptr<Program>, 96> programs_;
  unsigned vertexArray_ = 0, texture_ = 0, gradTexture_ = 0;
  std::unique_ptr<Overlays> overlays_;
  std::vector<glm::vec4> gradients_;    // staging for the gradient texture (RGBA32F: llvmpipe's fast path)
  glm::ivec3 gradLo_{0}, gradSize_{1};  // lattice box the gradient texture covers
  float measuredLipschitz_ = 1.0f, maxStep_ = 1e30f;
  GridShape textureShape_;
  GridGeometry geometry_;
  glm::vec3 activeMin_{0.0f}, activeMax_{0.0f};  // world box around the surface: where rays are traced
  bool hasSurface_ = false;
};

}  // namespace eddy
