// Whole-step and per-stage costs of the World on the falling-drop scene (no rendering).
//   bench_world --benchmark_filter=Step   (args: solver index (direct, treecode, poisson), vortons spacing in
//   mm, tracers, threads, x100 = poisson velocity.grid_factor (h / delta) or treecode velocity.theta in
//   hundredths, 0 = the default)
// Stage counters (ms) are means over the timed steps only.
#include <cstdio>
#include <string>

#include <benchmark/benchmark.h>

#include "engine/parallel.h"
#include "engine/scene.h"
#include "sim/density_splat.h"
#include "sim/world.h"

namespace {

const char* kSolvers[] = {"direct", "treecode", "poisson"};

eddy::SceneFile dropScene(double spacing, long tracers) {
  std::string ops = "[]";
  if (tracers > 0) {
    ops =
        R"([{"type": "emit", "target": "tracers", "shape": "sphere", "center": [0, 0.3, 0], "radius": 0.5, "count": )" +
        std::to_string(tracers) + "}]";
  }
  return eddy::parseScene(R"({"version": 1, "parameters": {"time.dt": 0.01, "fluid.ambient_density": 1000,
      "grid.spacing": 0.0125, "splat.kernel_scale": 3.0},
    "emitters": [{"type": "density_ball", "center": [0, 0.55, 0], "radius": 0.25, "density_excess": 300,
                  "spacing": )" +
                              std::to_string(spacing) + R"(}], "operations": )" + ops + "}",
                          "bench-drop.json");
}

// One full step: velocity stages, vorticity, advection, tracers, splat, SDF, diagnostics.
void BM_Step(benchmark::State& state) {
  eddy::parallel::setThreadCount(int(state.range(3)));
  eddy::World w;
  const std::string solver = kSolvers[state.range(0)];
  std::vector<std::string> set{"velocity.solver=" + solver};
  if (state.range(4) > 0) {  // poisson: h / delta; treecode: theta (both x 100)
    set.push_back(std::string(solver == "treecode" ? "velocity.theta=" : "velocity.grid_factor=") +
                  std::to_string(double(state.range(4)) * 1e-2));
  }
  w.load(dropScene(double(state.range(1)) * 1e-3, state.range(2)), 1, set);
  for (int n = 0; n < 3; ++n) w.step();  // let baroclinic vorticity appear before timing
  w.profiler().clear();
  for (auto _ : state) w.step();
  state.counters["vortons"] = double(w.vortons().size());
  state.counters["tracers"] = double(w.tracers().size());
  for (const auto& s : w.profiler().summary()) state.counters[s.name + "_ms"] = s.meanMs;
  state.SetLabel(solver);
  eddy::parallel::setThreadCount(0);
}
BENCHMARK(BM_Step)
    ->ArgNames({"solver", "spacing_mm", "tracers", "threads", "x100"})
    ->Args({0, 25, 0, 1, 0})
    ->Args({0, 25, 0, 2, 0})
    ->Args({1, 25, 0, 2, 0})
    ->Args({1, 14, 200000, 2, 0})
    ->Args({1, 14, 200000, 2, 80})  // theta 0.8: ~8e-4 on smooth vorticity (docs/benchmarks-velocity.md)
    ->Args({2, 14, 200000, 1, 0})
    ->Args({2, 14, 200000, 2, 0})
    ->Args({2, 14, 200000, 2,
            120})  // h = 1.2 delta: 4.8e-3 on this smooth field (docs/benchmarks-poisson.md)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Splat(benchmark::State& state) {
  eddy::parallel::setThreadCount(int(state.range(1)));
  eddy::World w;
  w.load(dropScene(double(state.range(0)) * 1e-3, 0));
  eddy::UniformGrid<float> grid(w.density().geometry());
  eddy::DensitySplatter splatter;
  for (auto _ : state) {
    splatter.splat(w.vortons(), 3.0f, grid);
    benchmark::DoNotOptimize(grid.data());
  }
  state.counters["vortons"] = double(w.vortons().size());
  state.counters["points"] = double(grid.size());
  eddy::parallel::setThreadCount(0);
}
BENCHMARK(BM_Splat)
    ->ArgNames({"spacing_mm", "threads"})
    ->Args({25, 1})
    ->Args({25, 2})
    ->Args({14, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The cost of the thermal scalars: one step of a density ball with density diffusion (scalars 0) against the
// same ball also carrying temperature, fuel and soot, each diffused, with the flame splatted and the
// reaction checked (scalars 1; the values are small, so the flow is the same). About 2e4 vortons.
void BM_ThermalScalars(benchmark::State& state) {
  eddy::parallel::setThreadCount(int(state.range(1)));
  const bool thermal = state.range(0) != 0;
  const std::string extra = thermal ? R"(, "temperature": 0.5, "fuel": 0.01, "smoke": 0.001)" : "";
  const std::string diffusivities =
      thermal
          ? R"(, "fluid.heat_diffusivity": 1e-5, "fluid.fuel_diffusivity": 1e-5, "fluid.smoke_diffusivity": 1e-5)"
          : "";
  const eddy::SceneFile scene = eddy::parseScene(
      R"({"version": 1, "parameters": {"time.dt": 0.01, "fluid.ambient_density": 1000, "grid.spacing": 0.0125,
        "splat.kernel_scale": 3.0, "velocity.solver": "treecode", "fluid.viscosity": 1e-5,
        "fluid.density_diffusivity": 1e-5)" +
          diffusivities + R"(},
      "emitters": [{"type": "density_ball", "center": [0, 0.55, 0], "radius": 0.25, "density_excess": 300,
                    "spacing": 0.015)" +
          extra + "}]}",
      "bench-thermal.json");
  eddy::World w;
  w.load(scene);
  for (int n = 0; n < 3; ++n) w.step();
  w.profiler().clear();
  for (auto _ : state) w.step();
  state.counters["vortons"] = double(w.vortons().size());
  for (const auto& s : w.profiler().summary()) state.counters[s.name + "_ms"] = s.meanMs;
  state.SetLabel(thermal ? "density + temperature, fuel, smoke, flame" : "density alone");
  eddy::parallel::setThreadCount(0);
}
BENCHMARK(BM_ThermalScalars)
    ->ArgNames({"scalars", "threads"})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

// A liquid's step (liquid.model = flip) on a dam break in a cubic 1 m tank of N^3 cells (h = 1 / N): a
// column a quarter of the tank wide and half its height across its full depth, so an eighth of the cells
// hold liquid at 8 particles each (N^3 particles).
//   bench_world --benchmark_filter=Liquid   (args: cells per axis, threads, viscosity)
// viscosity 0 is inviscid, 1 water's (1e-6 m^2/s), 2 a honey's (1e-2 m^2/s; nu dt / h^2 about 0.4 at 64^3).
// The stage counters split the step: the liquid's own stages (transfer, pressure, viscosity, advect, relax)
// and the rest (splat, identify, eikonal, diagnostics, health).
void BM_LiquidDamBreak(benchmark::State& state) {
  eddy::parallel::setThreadCount(int(state.range(1)));
  char h[32];
  std::snprintf(h, sizeof h, "%.17g", 1.0 / double(state.range(0)));
  const char* viscosity = state.range(2) == 0 ? "0" : state.range(2) == 1 ? "1e-6" : "1e-2";
  eddy::World w;
  w.setBudget({std::size_t(8) << 20, std::size_t(1) << 20});
  w.load(eddy::parseScene(R"({"version": 1, "parameters": {"liquid.model": "flip", "liquid.spacing": )" +
                              std::string(h) +
                              R"(, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [1, 1, 1],
      "fluid.ambient_density": 1.2, "time.dt": 0.01, "time.cfl": 1.0, "liquid.viscosity": )" +
                              std::string(viscosity) + R"(},
    "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": [0.25, 0.5, 1]}]})",
                          "bench-dam-break.json"));
  for (int n = 0; n < 3; ++n) w.step();  // the column starts to fall before timing
  w.profiler().clear();
  for (auto _ : state) w.step();
  state.counters["particles"] = double(w.vortons().size());
  state.counters["viscosity_iterations"] = double(w.stats().liquid.viscosityIterations);
  double liquid = 0.0, rest = 0.0;
  for (const auto& s : w.profiler().summary()) {
    state.counters[s.name + "_ms"] = s.meanMs;
    const bool own = s.name == "transfer" || s.name == "pressure" || s.name == "viscosity" ||
                     s.name == "advect" || s.name == "relax";
    (own ? liquid : rest) += s.meanMs;
  }
  state.counters["liquid_over_rest"] = rest > 0.0 ? liquid / rest : 0.0;
  eddy::parallel::setThreadCount(0);
}
BENCHMARK(BM_LiquidDamBreak)
    ->ArgNames({"cells", "threads", "viscosity"})
    ->Args({64, 2, 0})
    ->Args({96, 2, 0})
    ->Args({128, 2, 0})
    ->Args({64, 2, 1})
    ->Args({64, 2, 2})
    ->Args({128, 2, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
