// Colour maps of the debug overlays, in C++: the same formulas as assets/shaders/colormap.glsl (which the
// slice shader uses), so a test can predict an overlay pixel and the host can colour points. Keep both in
// step.
#pragma once

#include <algorithm>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

namespace eddy {

enum class ColorMap {
  Viridis = 0,    // sequential, perceptually uniform (density, |omega|, speed)
  Diverging = 1,  // blue - white - red, white at t = 0.5 (signed distance)
};

// Display RGB in [0, 1] for t in [0, 1] (clamped).
inline glm::vec3 colormap(ColorMap map, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  if (map == ColorMap::Diverging) {
    const glm::vec3 blue(0.23f, 0.30f, 0.75f), white(0.92f, 0.92f, 0.92f), red(0.70f, 0.02f, 0.15f);
    return t < 0.5f ? glm::mix(blue, white, 2.0f * t) : glm::mix(white, red, 2.0f * t - 1.0f);
  }
  const glm::vec3 c0(0.2777273272234177f, 0.005407344544966578f, 0.3340998053353061f);
  const glm::vec3 c1(0.1050930431085774f, 1.404613529898575f, 1.384590162594685f);
  const glm::vec3 c2(-0.3308618287255563f, 0.214847559468213f, 0.09509516302823659f);
  const glm::vec3 c3(-4.634230498983486f, -5.799100973351585f, -19.33244095627987f);
  const glm::vec3 c4(6.228269936347081f, 14.17993336680509f, 56.69055260068105f);
  const glm::vec3 c5(4.776384997670288f, -13.74514537774601f, -65.35303263337234f);
  const glm::vec3 c6(-5.435455855934631f, 4.645852612178535f, 26.3124352495832f);
  return glm::clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6))))), glm::vec3(0.0f),
                    glm::vec3(1.0f));
}

}  // namespace eddy
