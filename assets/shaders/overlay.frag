#version 330 core
// Flat colour; round points when uRound is set (a square point sprite with its corners cut).
in vec3 vColor;
uniform bool uRound;
out vec4 fragColor;
void main() {
  if (uRound && length(gl_PointCoord - 0.5) > 0.5) discard;
  fragColor = vec4(vColor, 1.0);
}
