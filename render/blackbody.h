// blackbodyColor(T): the colour of a black body at absolute temperature T (K) in linear sRGB, normalised so
// its largest channel is 1. Planck's law integrated over 380-780 nm (5 nm steps) against the CIE 1931
// 2-degree colour-matching functions in Wyman, Sloan and Shirley's multi-lobe Gaussian fit (JCGT 2(2), 2013),
// then XYZ -> linear sRGB (IEC 61966-2-1, D65); chromaticities outside the sRGB gamut (below ~1900 K the blue
// channel goes negative) are clipped to 0. The raymarcher tabulates it for fire emission (a 1D texture over
// 1/T), so the shader and the tests share this one definition. Pure math, no GL.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/vec3.hpp>

namespace eddy {

namespace blackbody_detail {
// One lobe of the CIE fit: a Gaussian with a different width on each side of its peak (wavelengths in nm).
inline double lobe(double lambda, double mu, double sigmaBelow, double sigmaAbove) {
  const double t = (lambda - mu) / (lambda < mu ? sigmaBelow : sigmaAbove);
  return std::exp(-0.5 * t * t);
}
}  // namespace blackbody_detail

inline glm::vec3 blackbodyColor(double kelvin) {
  using blackbody_detail::lobe;
  kelvin = std::max(kelvin, 100.0);
  constexpr double c2 = 1.4387769e7;  // second radiation constant h c / k, in nm K
  double x = 0.0, y = 0.0, z = 0.0;
  for (double l = 380.0; l <= 780.0; l += 5.0) {
    // Spectral radiance up to a constant factor (it cancels in the normalisation).
    const double b = std::pow(l / 500.0, -5.0) / std::expm1(c2 / (l * kelvin));
    x += b * (1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) -
              0.065 * lobe(l, 501.1, 20.4, 26.2));
    y += b * (0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1));
    z += b * (1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8));
  }
  const double r = 3.2406 * x - 1.5372 * y - 0.4986 * z;
  const double g = -0.9689 * x + 1.8758 * y + 0.0415 * z;
  const double bl = 0.0557 * x - 0.2040 * y + 1.0570 * z;
  const double top = std::max({r, g, bl});
  if (!(top > 0.0)) return glm::vec3(0.0f);
  return glm::vec3(float(std::max(r, 0.0) / top), float(std::max(g, 0.0) / top),
                   float(std::max(bl, 0.0) / top));
}

// The table's parameterisation: u in [0, 1] linear in 1/T between kBlackbodyMinKelvin and kBlackbodyMaxKelvin
// (colour changes about evenly in reciprocal temperature); temperatures outside clamp to the ends.
inline constexpr double kBlackbodyMinKelvin = 400.0, kBlackbodyMaxKelvin = 40000.0;
inline double blackbodyTableKelvin(double u) {
  const double inv = 1.0 / kBlackbodyMinKelvin + u * (1.0 / kBlackbodyMaxKelvin - 1.0 / kBlackbodyMinKelvin);
  return 1.0 / inv;
}

}  // namespace eddy
