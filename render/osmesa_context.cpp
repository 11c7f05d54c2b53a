#include "render/osmesa_context.h"

// glad first: GL/osmesa.h pulls in GL/gl.h, which must not declare the GL functions glad provides.
#include <glad/gl.h>
#include <GL/osmesa.h>

#include "render/gl_loader.h"
#include "render/gl_unavailable_error.h"

namespace eddy {
namespace {

// OSMesa's gallium back end refuses larger buffers (SWRAST_MAX_WIDTH/HEIGHT is 16384).
constexpr int kMaxSize = 16384;

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void checkSize(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxSize || height > kMaxSize)
    throw GlUnavailableError("OSMesa: frame size " + sizeText(width, height) + " is outside [1, " +
                             std::to_string(kMaxSize) + "] in each dimension");
}

GlProc osmesaProc(const char* name) {
  return reinterpret_cast<GlProc>(OSMesaGetProcAddress(name));
}

}  // namespace

int OsmesaContext::maxSize() {
  return kMaxSize;
}

std::unique_ptr<OsmesaContext> OsmesaContext::create(int width, int height) {
  checkSize(width, height);
  std::unique_ptr<OsmesaContext> self(new OsmesaContext());
  for (const int version : {45, 33}) {
    const int attributes[] = {OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              0,
                              OSMESA_STENCIL_BITS,
                              0,
                              OSMESA_PROFILE,
                              OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              version / 10,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              version % 10,
                              0};
    self->context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (self->context_) break;
  }
  if (!self->context_)
    throw GlUnavailableError(
        "OSMesa: could not create an OpenGL 4.5 or 3.3 core context (is libOSMesa's llvmpipe "
        "driver installed?)");
  self->bind(width, height);
  return self;
}

OsmesaContext::~OsmesaContext() {
  if (context_) OSMesaDestroyContext(context_);
}

void OsmesaContext::bind(int width, int height) {
  checkSize(width, height);
  std::vector<std::uint8_t> buffer(std::size_t(width) * std::size_t(height) * 4);
  if (!OSMesaMakeCurrent(context_, buffer.data(), GL_UNSIGNED_BYTE, width, height))
    throw GlUnavailableError("OSMesa: could not bind a " + sizeText(width, height) + " RGBA8 buffer");
  buffer_ = std::move(buffer);
  width_ = width;
  height_ = height;
  version_ = loadGlFunctions(osmesaProc);
}

void OsmesaContext::resize(int width, int height) {
  if (width == width_ && height == height_) return;
  bind(width, height);
}

void OsmesaContext::makeCurrent() {
  if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
    throw GlUnavailableError("OSMesa: could not make the context current again");
  loadGlFunctions(osmesaProc);
}

}  // namespace eddy
