// Colour maps shared by the overlay shaders; render/colormap.h mirrors them in C++ (tests compare the two), so
// change both together. Input t in [0, 1] (clamped); output display RGB in [0, 1] (no tone mapping).

// Viridis as a degree-6 polynomial fit (Matt Zucker's fit of matplotlib's map): perceptually uniform.
vec3 colormapViridis(float t) {
  t = clamp(t, 0.0, 1.0);
  const vec3 c0 = vec3(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
  const vec3 c1 = vec3(0.1050930431085774, 1.404613529898575, 1.384590162594685);
  const vec3 c2 = vec3(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
  const vec3 c3 = vec3(-4.634230498983486, -5.799100973351585, -19.33244095627987);
  const vec3 c4 = vec3(6.228269936347081, 14.17993336680509, 56.69055260068105);
  const vec3 c5 = vec3(4.776384997670288, -13.74514537774601, -65.35303263337234);
  const vec3 c6 = vec3(-5.435455855934631, 4.645852612178535, 26.3124352495832);
  return clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6))))), 0.0, 1.0);
}

// Diverging blue - white - red with white at t = 0.5 (the SDF's zero level when the range is symmetric).
vec3 colormapDiverging(float t) {
  t = clamp(t, 0.0, 1.0);
  const vec3 blue = vec3(0.23, 0.30, 0.75), white = vec3(0.92, 0.92, 0.92), red = vec3(0.70, 0.02, 0.15);
  return t < 0.5 ? mix(blue, white, 2.0 * t) : mix(white, red, 2.0 * t - 1.0);
}

// 0 viridis, 1 diverging (render/colormap.h's ColorMap).
vec3 colormap(int map, float t) { return map == 1 ? colormapDiverging(t) : colormapViridis(t); }
