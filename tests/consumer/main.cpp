// An engine's view of Eddy: load a scene, step the World, read its diagnostics and the signed distance
// field the renderer draws, and render one frame offscreen. Prints one line; exits 1 on any failure.
#include <cmath>
#include <cstdio>
#include <exception>

#include "engine/scene.h"
#include "render/offscreen_renderer.h"
#include "sim/world.h"

int main() try {
  const eddy::SceneFile scene = eddy::parseScene(R"({
    "version": 1, "name": "consumer",
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.05, "fluid.gravity": [0, 0, 0],
                   "vorticity.baroclinic": 0},
    "emitters": [{"type": "vortex_ring", "center": [0, 0, 0], "axis": [0, 1, 0], "ring_radius": 0.4,
                  "core_radius": 0.1, "circulation": 1.0, "vortons": 800, "density_excess": 1.0}]})",
                                                 "consumer.json");
  eddy::World world;
  world.setBudget({.maxVortons = 500'000, .maxTracers = 1'000'000});
  world.load(scene);
  world.parameters().set("fluid.viscosity", 0.001, "consumer");
  const double y0 = world.stats().diagnostics.centroid.y;
  for (int i = 0; i < 10; ++i) world.step();
  const eddy::Diagnostics& d = world.stats().diagnostics;
  const eddy::FrameView frame = world.frameView();
  const bool moved = d.centroid.y > y0;  // a ring travels along its axis

  eddy::RenderSettings settings;
  settings.width = 160;
  settings.height = 90;
  const auto renderer = eddy::OffscreenRenderer::create(settings.width, settings.height);
  const eddy::Image image = renderer->render(frame, eddy::Camera{}, settings);
  std::printf(
      "consumer: step %lld, %zu vortons, energy %.4g J, centroid rose %.3g m, surface %s, %dx%d image\n",
      (long long)world.stats().step, world.vortons().size(), d.kineticEnergy, d.centroid.y - y0,
      frame.hasSurface ? "yes" : "no", image.width, image.height);
  return moved && std::isfinite(d.kineticEnergy) && frame.hasSurface && image.width == settings.width ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "consumer: %s\n", e.what());
  return 1;
}
