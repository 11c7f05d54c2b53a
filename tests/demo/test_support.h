// Shared helpers of the demo tests: a small, fast scene.
#pragma once

#include <string>

#include "engine/scene.h"

namespace eddy::test {

// A ~270-vorton falling drop on a coarse grid: a step takes milliseconds, so tests can take many.
inline SceneFile smallScene() {
  return parseScene(R"({
    "version": 1, "name": "small-drop",
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.04, "grid.padding": 2, "splat.kernel_scale": 2.0},
    "emitters": [{"type": "density_ball", "center": [0.0, 0.3, 0.0], "radius": 0.2, "density_excess": 300.0,
                  "spacing": 0.05}],
    "camera": {"eye": [0.0, 0.4, 1.6], "target": [0.0, 0.2, 0.0], "up": [0.0, 1.0, 0.0], "fov_y": 45.0},
    "render": {"ground_height": -0.3}
  })",
                    "small-drop.json");
}

}  // namespace eddy::test
