#include "reference_scenes.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

namespace eddy::reference {

UniformGrid<float> sampleSdf(int n, const std::function<float(glm::vec3)>& f, float band) {
  GridGeometry g;
  g.shape = {n, n, n};
  g.origin = glm::vec3(-1.0f);
  g.spacing = 2.0f / float(n - 1);
  UniformGrid<float> grid(g);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const float d = f(grid.position(i, j, k));
        grid.at(i, j, k) = band > 0.0f ? std::clamp(d, -band, band) : d;
      }
  return grid;
}

namespace {

RenderSettings small() {
  RenderSettings s;
  s.width = 320;
  s.height = 180;
  return s;
}

FrameView frameOf(const UniformGrid<float>& sdf, float band) {
  FrameView f;
  f.sdf = &sdf;
  f.hasSurface = true;
  f.sdfMaxDistance = band;
  return f;
}

}  // namespace

std::vector<Scene> scenes() {
  std::vector<Scene> out;
  out.push_back({"sphere", [](OffscreenRenderer& r) {
                   const UniformGrid<float> sdf =
                       sampleSdf(64, [](glm::vec3 p) { return glm::length(p) - 0.5f; });
                   Camera c;
                   c.eye = {0.0f, 0.6f, 2.6f};
                   return r.render(frameOf(sdf, 0.0f), c, small());
                 }});
  out.push_back({"torus", [](OffscreenRenderer& r) {
                   // Tilted about x by 30 degrees; a 5-cell band like the simulation's SDF.
                   const float ca = std::cos(0.5236f), sa = std::sin(0.5236f);
                   const int n = 72;
                   const float band = 5.0f * 2.0f / float(n - 1);
                   const UniformGrid<float> sdf = sampleSdf(
                       n,
                       [&](glm::vec3 p) {
                         const glm::vec3 q(p.x, ca * p.y - sa * p.z, sa * p.y + ca * p.z);
                         const glm::vec2 t(glm::length(glm::vec2(q.x, q.z)) - 0.55f, q.y);
                         return glm::length(t) - 0.2f;
                       },
                       band);
                   RenderSettings s = small();
                   s.normalFilter = NormalFilter::Trilinear;
                   s.liquidColor = {0.8f, 0.45f, 0.3f};
                   s.absorption = 3.0f;
                   Camera c;
                   c.eye = {1.2f, 1.3f, 2.2f};
                   return r.render(frameOf(sdf, band), c, s);
                 }});
  out.push_back({"blobs-overlays", [](OffscreenRenderer& r) {
                   const UniformGrid<float> sdf = sampleSdf(64, [](glm::vec3 p) {
                     const float a = glm::length(p - glm::vec3(-0.3f, 0.0f, 0.0f)) - 0.35f;
                     const float b = glm::length(p - glm::vec3(0.35f, 0.1f, 0.0f)) - 0.3f;
                     const float h = std::clamp(0.5f + 0.5f * (b - a) / 0.25f, 0.0f, 1.0f);  // smooth union
                     return b + (a - b) * h - 0.25f * h * (1.0f - h);
                   });
                   std::vector<glm::vec3> vortons, tracers;
                   std::vector<float> omega;
                   for (int i = 0; i < 24;
                        ++i) {  // a ring of vortons with rising |omega|, a helix of tracers
                     const float a = 6.2831853f * float(i) / 24.0f;
                     vortons.push_back({0.7f * std::cos(a), -0.5f, 0.7f * std::sin(a)});
                     omega.push_back(float(i));
                     tracers.push_back(
                         {0.8f * std::cos(2.0f * a), -0.8f + 0.07f * float(i), 0.8f * std::sin(2.0f * a)});
                   }
                   FrameView f = frameOf(sdf, 0.0f);
                   f.vortonPositions = vortons;
                   f.vortonVorticity = omega;
                   f.tracerPositions = tracers;
                   RenderSettings s = small();
                   s.slice = SliceField::Sdf;
                   s.sliceAxis = 0;
                   s.slicePosition = 0.2f;
                   s.showBounds = true;
                   s.showVortons = true;
                   s.showTracers = true;
                   s.tracerPointSize = 3.0f;
                   Camera c;
                   c.eye = {1.6f, 1.0f, 2.4f};
                   return r.render(f, c, s);
                 }});
  return out;
}

}  // namespace eddy::reference
