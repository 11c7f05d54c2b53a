#version 330 core
// A slice quad in world space (uMode 0) or the colour bar in clip space (uMode 1, identity uViewProj);
// aValue carries the bar's colour-map coordinate. Host: render/overlays.cpp.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in float aValue;
uniform mat4 uViewProj;
out vec3 vWorld;
out float vValue;
void main() {
  gl_Position = uViewProj * vec4(aPosition, 1.0);
  vWorld = aPosition;
  vValue = aValue;
}
