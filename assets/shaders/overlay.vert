#version 330 core
// Debug overlay geometry (points and lines) in world space with a colour per vertex. Host: render/overlays.cpp.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aColor;
uniform mat4 uViewProj;  // render/camera_math.h: the projection the raymarcher's rays invert
uniform float uPointSize;
out vec3 vColor;
void main() {
  gl_Position = uViewProj * vec4(aPosition, 1.0);
  gl_PointSize = uPointSize;
  vColor = aColor;
}
