// Overlays: the debug layers drawn over the raymarched picture in extra GL passes, each a RenderSettings
// toggle: vortons (round points coloured by |omega|), tracers (points), an axis-aligned slice of the density,
// SDF, temperature, smoke or flame grid with a colour bar, velocity arrows on the slice plane (and at each
// body: its velocity and angular velocity) and the grid bounds. GL through glad only (works in an OSMesa
// context and a GLFW window); same lifetime rules as Raymarcher, which owns one. No depth test: overlays show
// through the liquid, which is translucent anyway.
#pragma once

#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/frame_view.h"
#include "engine/uniform_grid.h"
#include "render/render_settings.h"

namespace eddy {

// What the last upload mapped to the ends of the colour maps (the bar has no text: a UI labels it).
struct OverlayInfo {
  bool slice = false;                      // a slice was drawn
  float sliceMin = 0.0f, sliceMax = 0.0f;  // field values at the bottom and top of the colour bar
  float slicePlane = 0.0f;                 // world coordinate of the slice plane along sliceAxis
  float vortonOmegaMax = 0.0f;             // |omega| at the top of the vortons' map (1/s)
  float velocityMax = 0.0f;                // the largest speed among the drawn arrows (m/s)
};

class Overlays {
 public:
  // Compiles the overlay shaders (~tens of ms on llvmpipe); throws std::runtime_error on a shader error.
  Overlays();
  ~Overlays();
  Overlays(const Overlays&) = delete;
  Overlays& operator=(const Overlays&) = delete;

  // Copies what the enabled toggles need (only those): vertex buffers for points and lines, the slice field
  // into a 3D texture. Missing data (no vortons, a null sliced field or velocity) just draws nothing.
  void upload(const FrameView& frame, const RenderSettings& settings);
  // Draws the enabled, uploaded overlays into the bound framebuffer's viewport (0, 0, width, height).
  void draw(const Camera& camera, const RenderSettings& settings, int width, int height);
  const OverlayInfo& info() const { return info_; }

  // World coordinate along `axis` (0 x, 1 y, 2 z) of the slice plane at `position` in [0, 1] of the grid's
  // extent (first to last lattice point); the slice quad spans the grid's extent on the other two axes.
  static float slicePlane(const GridGeometry& g, int axis, float position);

 private:
  struct Vertex {
    glm::vec3 position, color;
  };
  struct Buffer {  // one vertex array and buffer of Vertex
    unsigned array = 0, buffer = 0;
    int count = 0;
  };
  void fill(Buffer& b, const std::vector<Vertex>& vertices);

  unsigned pointProgram_ = 0, sliceProgram_ = 0;
  Buffer vortons_, tracers_, lines_;  // lines_: bounds and arrows (GL_LINES pairs)
  unsigned sliceArray_ = 0, sliceBuffer_ = 0, sliceTexture_ = 0;
  GridShape sliceShape_;
  GridGeometry sliceGeometry_;
  bool hasSlice_ = false;
  SliceField sliceField_ = SliceField::Off;
  std::vector<Vertex> staging_;
  OverlayInfo info_;
};

}  // namespace eddy
