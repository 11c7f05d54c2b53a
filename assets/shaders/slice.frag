#version 330 core
// Colour-mapped field on a slice plane (uMode 0: trilinear sample of the 3D texture of whichever grid is sliced
// -- density, SDF, temperature, smoke or flame -- the same basis as UniformGrid::sample) or the colour bar (uMode 1: the map over the interpolated coordinate). colormap()
// comes from colormap.glsl, which the host inserts after the #version line.
in vec3 vWorld;
in float vValue;
uniform sampler3D uField;
uniform vec3 uTexScale;   // tex = world * uTexScale + uTexOffset (texel centres on lattice points)
uniform vec3 uTexOffset;
uniform vec2 uRange;      // field values mapped to t = 0 and t = 1
uniform int uMap;         // render/colormap.h ColorMap
uniform int uMode;
out vec4 fragColor;
void main() {
  float t = vValue;
  if (uMode == 0) {
    float v = texture(uField, vWorld * uTexScale + uTexOffset).r;
    t = (v - uRange.x) / (uRange.y - uRange.x);
  }
  fragColor = vec4(colormap(uMap, t), 1.0);
}
