#include "render/offscreen_renderer.h"

#include <glad/gl.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

#include "render/osmesa_context.h"
#include "render/raymarcher.h"
#include "engine/profiler.h"

namespace eddy {
namespace {

using Clock = std::chrono::steady_clock;
void throwOnGlError(const char* where) {
  if (const GLenum error = glGetError(); error != GL_NO_ERROR)
    throw std::runtime_error(std::string("OffscreenRenderer: GL error 0x") + std::to_string(error) +
                             " during " + where);
}

}  // namespace

std::unique_ptr<OffscreenRenderer> OffscreenRenderer::create(int width, int height) {
  std::unique_ptr<OffscreenRenderer> self(new OffscreenRenderer());
  self->context_ = OsmesaContext::create(width, height);
  self->raymarcher_ = std::make_unique<Raymarcher>();
  throwOnGlError("set-up");
  return self;
}

OffscreenRenderer::~OffscreenRenderer() {
  // GL objects must go while their context is still alive.
  raymarcher_.reset();
  context_.reset();
}

Image OffscreenRenderer::render(const FrameView& frame, const Camera& camera,
                                const RenderSettings& settings) {
  context_->resize(settings.width, settings.height);
  const int w = context_->width(), h = context_->height();

  auto start = Clock::now();
  raymarcher_->upload(frame, settings);
  timings_.uploadMs = msSince(start);

  start = Clock::now();
  raymarcher_->draw(camera, settings, w, h);
  glFinish();  // the OSMesa buffer is complete only once llvmpipe is done
  throwOnGlError("render");
  timings_.drawMs = msSince(start);

  start = Clock::now();
  Image image(w, h);
  const std::size_t row = std::size_t(w) * 4;
  const std::uint8_t* pixels = context_->pixels();
  for (int y = 0; y < h; ++y)  // GL is bottom row first, Image top row first
    std::memcpy(image.pixel(0, y), pixels + std::size_t(h - 1 - y) * row, row);
  timings_.readbackMs = msSince(start);
  return image;
}

const OverlayInfo& OffscreenRenderer::overlayInfo() const {
  return raymarcher_->overlayInfo();
}

float OffscreenRenderer::measuredLipschitz() const {
  return raymarcher_->measuredLipschitz();
}

std::size_t OffscreenRenderer::meshUploads() const {
  return raymarcher_->meshUploads();
}

std::string OffscreenRenderer::glVersion() const {
  return context_->glVersion();
}

}  // namespace eddy
