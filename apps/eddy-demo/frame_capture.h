// Reads the bound framebuffer back into an Image (top row first, opaque). For the default framebuffer of a
// double-buffered window this reads the back buffer: call it before swapping, after drawing.
// Needs a current GL context with functions loaded by loadGlFunctions.
#pragma once

#include "engine/image.h"

namespace eddy {

Image readFramebuffer(int width, int height);

}  // namespace eddy
