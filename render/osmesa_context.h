// OsmesaContext: a headless OpenGL core context (OSMesa, llvmpipe) rendering into a CPU RGBA8 buffer.
// The only component that knows about OSMesa. Creating one makes it current on the calling thread and loads
// the GL functions through glad; use it from that thread only.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct osmesa_context;  // OSMesa's opaque context (OSMesaContext is a pointer to it)

namespace eddy {

class OsmesaContext {
 public:
  // Asks for GL 4.5 core, then 3.3 core. Throws GlUnavailableError naming the size and versions tried when
  // no context can be created, the size is outside [1, maxSize()], or the buffer cannot be bound.
  static std::unique_ptr<OsmesaContext> create(int width, int height);
  ~OsmesaContext();
  OsmesaContext(const OsmesaContext&) = delete;
  OsmesaContext& operator=(const OsmesaContext&) = delete;

  // Rebinds the context to a buffer of the new size (no-op when unchanged); throws like create().
  void resize(int width, int height);
  // Makes this context current again (after another context was used on this thread) and reloads glad.
  void makeCurrent();

  int width() const { return width_; }
  int height() const { return height_; }
  // The colour buffer, RGBA8, bottom row first (GL's order); valid after glFinish, until the next resize.
  const std::uint8_t* pixels() const { return buffer_.data(); }
  const std::string& glVersion() const { return version_; }
  // Largest width/height accepted (the driver's viewport limit, never above 16384).
  static int maxSize();

 private:
  OsmesaContext() = default;
  void bind(int width, int height);

  osmesa_context* context_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  int width_ = 0, height_ = 0;
  std::string version_;
};

}  // namespace eddy
