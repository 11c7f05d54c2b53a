#include "apps/eddy-demo/frame_capture.h"

#include <glad/gl.h>

namespace eddy {

Image readFramebuffer(int width, int height) {
  Image img(width, height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glFinish();
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
  img.flipVertically();
  // The window's alpha is whatever blending left there; a PNG of what is shown is opaque.
  for (std::size_t i = 3; i < img.rgba.size(); i += 4) img.rgba[i] = 255;
  return img;
}

}  // namespace eddy
