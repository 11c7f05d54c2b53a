// The scenes of the reference-image test, shared by the test (which compares) and render_reference (which
// writes assets/reference/*.png, run deliberately by scripts/regenerate-reference-images). Analytic SDFs
// built here, so the pictures depend on the renderer only, not on the simulation.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/frame_view.h"
#include "engine/image.h"
#include "engine/uniform_grid.h"
#include "render/offscreen_renderer.h"
#include "render/render_settings.h"

namespace eddy::reference {

// n^3 grid over [-1, 1]^3 holding f(p), clamped to +-band world units when band > 0 (like the simulation's).
UniformGrid<float> sampleSdf(int n, const std::function<float(glm::vec3)>& f, float band = 0.0f);

struct Scene {
  std::string name;  // assets/reference/<name>.png
  std::function<Image(OffscreenRenderer&)> render;
};

// sphere (shaded), torus (shaded, tilted, trilinear normals), blobs-overlays (two blobs, SDF slice, bounds,
// synthetic vortons and tracers). 320x180 each.
std::vector<Scene> scenes();

}  // namespace eddy::reference
