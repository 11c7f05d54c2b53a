// OffscreenRenderer: headless frames of a FrameView as Images, through OSMesa (llvmpipe) and the Raymarcher.
// Owns its GL context; use one instance from one thread. Creation compiles the default pass variant's
// shaders (llvmpipe JIT; other views compile on first use); frame costs are in docs/benchmarks-render.md.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "engine/frame_view.h"
#include "engine/image.h"
#include "render/gl_unavailable_error.h"
#include "render/overlays.h"
#include "render/render_settings.h"

namespace eddy {

class OsmesaContext;
class Raymarcher;

// Wall-clock milliseconds of the last render() by phase.
struct RenderTimings {
  double uploadMs = 0.0;    // SDF copy into the 3D texture
  double drawMs = 0.0;      // raymarch, including waiting for llvmpipe to finish
  double readbackMs = 0.0;  // copy (and flip) into the Image
};

class OffscreenRenderer {
 public:
  // Throws GlUnavailableError with a clear message if the size is outside [1, 16384] or no OSMesa GL 4.5
  // / 3.3 core context can be created.
  static std::unique_ptr<OffscreenRenderer> create(int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Uploads frame.sdf (when present), raymarches it and returns a top-row-first RGBA image of settings' size
  // (the context is resized first when that differs; invalid sizes throw GlUnavailableError).
  Image render(const FrameView& frame, const Camera& camera, const RenderSettings& settings);

  std::string glVersion() const;  // e.g. "4.5 (Core Profile) Mesa 22.3.6"
  const RenderTimings& lastTimings() const { return timings_; }
  // Colour-map ranges of the last render's overlays, and the Lipschitz bound its SDF upload measured.
  const OverlayInfo& overlayInfo() const;
  float measuredLipschitz() const;
  // How many mesh bodies' lattices the renderer has copied into textures so far (Raymarcher::meshUploads).
  std::size_t meshUploads() const;

 private:
  OffscreenRenderer() = default;
  std::unique_ptr<OsmesaContext> context_;
  std::unique_ptr<Raymarcher> raymarcher_;
  RenderTimings timings_;
};

}  // namespace eddy
