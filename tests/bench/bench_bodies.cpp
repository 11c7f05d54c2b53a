// The cost of solid bodies per step: the falling drop (about 2e4 vortons at 16 mm) with 0 or 5 fixed spheres
// below and around it, so that the drop falls among them.
//   bench_bodies --benchmark_filter=Bodies   (args: bodies, sphere radius in mm, vorton spacing in mm)
// The ratio of the 5-body and 0-body rows of the same spacing is the bodies' cost; the rows with other radii
// and spacings show how it grows with the bodies' surface area (collocation points) and the vorton count.
#include <string>

#include <benchmark/benchmark.h>

#include "engine/scene.h"
#include "sim/world.h"

namespace {

eddy::SceneFile scene(long bodies, double radius, double spacing) {
  std::string list = "[";
  const double at[5][3] = {
      {0, -0.15, 0}, {0.4, -0.05, 0}, {-0.4, -0.05, 0}, {0, -0.05, 0.4}, {0, -0.05, -0.4}};
  for (long b = 0; b < bodies; ++b) {
    if (b) list += ",";
    list += R"({"type": "sphere", "radius": )" + std::to_string(radius) + R"(, "position": [)" +
            std::to_string(at[b][0]) + "," + std::to_string(at[b][1]) + "," + std::to_string(at[b][2]) + "]}";
  }
  list += "]";
  return eddy::parseScene(R"({"version": 1, "parameters": {"time.dt": 0.01, "fluid.ambient_density": 1000,
      "velocity.solver": "treecode", "velocity.theta": 0.8, "grid.spacing": 0.0125, "splat.kernel_scale": 3.0,
      "walls.panel_spacing": 0.02},
    "bodies": )" + list + R"(,
    "emitters": [{"type": "density_ball", "center": [0, 0.35, 0], "radius": 0.25, "density_excess": 300,
                  "spacing": )" +
                              std::to_string(spacing) + "}]}",
                          "bench-bodies.json");
}

void BM_Bodies(benchmark::State& state) {
  eddy::World w;
  w.load(scene(state.range(0), double(state.range(1)) * 1e-3, double(state.range(2)) * 1e-3));
  for (int n = 0; n < 3; ++n) w.step();
  w.profiler().clear();
  for (auto _ : state) w.step();
  std::size_t points = 0;
  for (std::size_t b = 0; b < w.bodies().bodies().size(); ++b)
    points += w.bodies().boundary(b).collocationCount();
  state.counters["vortons"] = double(w.vortons().size());
  state.counters["collocation"] = double(points);
  for (const auto& s : w.profiler().summary()) state.counters[s.name + "_ms"] = s.meanMs;
}
BENCHMARK(BM_Bodies)
    ->ArgNames({"bodies", "radius_mm", "spacing_mm"})
    ->Args({0, 80, 16})
    ->Args({5, 80, 16})
    ->Args({5, 50, 16})
    ->Args({5, 120, 16})
    ->Args({0, 80, 20})
    ->Args({5, 80, 20})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);

}  // namespace
