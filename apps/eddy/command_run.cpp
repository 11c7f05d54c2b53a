// eddy run SCENE.json: steps the World, writes frames, stats.jsonl and summary.json.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/eddy/cli.h"
#include "apps/eddy/commands.h"
#include "apps/eddy/scene_options.h"
#include "engine/error.h"
#include "engine/image.h"
#include "engine/parallel.h"
#include "engine/scene.h"
#include "render/offscreen_renderer.h"
#include "sim/world.h"

namespace eddy {
namespace {

constexpr const char* kRunHelp = R"(usage: eddy run SCENE.json [options]

Steps the scene's simulation, writing PNG frames, stats.jsonl (one JSON object per step, step 0 included) and
summary.json (per-stage timing table and totals) into the output folder, and prints the timing table.

options:
  --steps N          steps to run, N in [0, 10000000] (default 120)
  --out DIR          output folder, created if missing (default out/<scene name>)
  --frames-every K   write frame_NNNNN.png every K steps, K in [0, 10000000]; 0 writes no frames (default 1)
  --set KEY=VALUE    override a declared parameter after the scene's own (repeatable), e.g. --set time.dt=0.005
  --threads T        worker threads, T in [0, 1024]; 0 = all cores (default 0)
  --seed S           seed of randomized emitters, S in [0, 2^63) (default 1)
  --width W          frame width in pixels, [1, 16384] (default: the scene's render.width, else 640)
  --height H         frame height in pixels, [1, 16384] (default: the scene's render.height, else 360)
  --quiet            no progress line and no timing table
  --list-parameters  print every declared parameter with its range, unit and description, then exit
  --help             this text
)";

std::string sceneName(const SceneFile& scene) {
  if (!scene.name.empty()) return scene.name;
  return std::filesystem::path(scene.path).stem().string();
}

void printParameters() {
  ParameterSet p;
  World::declareParameters(p);
  for (const auto& s : p.specs()) {
    std::printf("%-24s %-7s ", s.name.c_str(), toString(s.type).c_str());
    if (s.type == ParameterType::Choice) {
      std::string c;
      for (const auto& x : s.choices) c += (c.empty() ? "" : "|") + x;
      std::printf("%-30s", c.c_str());
    } else if (s.type != ParameterType::Bool) {
      char range[64];
      std::snprintf(range, sizeof range, "[%g, %g] %s", s.minimum, s.maximum, s.unit.c_str());
      std::printf("%-30s", range);
    } else {
      std::printf("%-30s", "true|false");
    }
    std::printf(" %s\n", s.description.c_str());
  }
}

}  // namespace

int runRunCommand(const std::vector<std::string>& argv) {
  cli::Args a(argv);
  SceneOptions o;
  std::string outDir;
  long long steps = 120, framesEvery = 1;
  bool quiet = false;
  while (!a.done()) {
    const std::string arg = a.next();
    if (arg == "--help" || arg == "-h") {
      std::cout << kRunHelp;
      return 0;
    } else if (arg == "--list-parameters") {
      printParameters();
      return 0;
    } else if (arg == "--steps") {
      steps = a.integer(arg, 0, 10'000'000);
    } else if (arg == "--out") {
      outDir = a.value(arg);
    } else if (arg == "--frames-every") {
      framesEvery = a.integer(arg, 0, 10'000'000);
    } else if (arg == "--quiet") {
      quiet = true;
    } else {
      parseSceneOption(a, arg, o, "run");
    }
  }
  World world;
  const LoadedScene loaded = loadScene(o, world, "run");
  const SceneFile& scene = loaded.scene;
  const Camera& camera = loaded.camera;
  const RenderSettings& render = loaded.render;
  const long long seed = o.seed;

  if (outDir.empty()) outDir = "out/" + sceneName(scene);
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (ec) throw InputError(describe(outDir, "--out", "cannot create the output folder: " + ec.message()));
  std::ofstream stats(outDir + "/stats.jsonl");
  if (!stats) throw InputError(describe(outDir + "/stats.jsonl", "--out", "cannot write"));

  std::unique_ptr<OffscreenRenderer> renderer;
  if (framesEvery > 0) {
    try {
      renderer = OffscreenRenderer::create(render.width, render.height);
    } catch (const GlUnavailableError& e) {
      throw InputError(std::string("no OpenGL for frames: ") + e.what() +
                       " (install libosmesa6, or run with --frames-every 0 for statistics only)");
    }
  }

  const bool progress = !quiet && cli::isTerminal(2);
  Profiler& prof = world.profiler();
  int frames = 0;
  auto emitFrame = [&] {
    if (renderer && world.stats().step % framesEvery == 0) {
      Image img;
      {
        auto scope = prof.scope("render");
        img = renderer->render(world.frameView(), camera, render);
      }
      auto scope = prof.scope("png");
      char name[64];
      std::snprintf(name, sizeof name, "/frame_%05lld.png", static_cast<long long>(world.stats().step));
      writePng(outDir + name, img);
      ++frames;
    }
    stats << world.statsJson().dump() << '\n';
  };

  const auto start = std::chrono::steady_clock::now();
  emitFrame();
  for (long long n = 1; n <= steps; ++n) {
    world.step();
    emitFrame();
    if (progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = double(n) / std::max(elapsed, 1e-9);
      std::fprintf(stderr, "\rstep %lld/%lld  %.1f steps/s  ETA %.1f s  t=%.3f s   ", n, steps, rate,
                   double(steps - n) / rate, world.stats().time);
      std::fflush(stderr);
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  stats.close();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json summary;
  summary["scene"] = scene.path;
  summary["name"] = sceneName(scene);
  summary["steps"] = steps;
  summary["frames"] = frames;
  summary["threads"] = parallel::threadCount();
  summary["seed"] = seed;
  summary["wall_s"] = wall;
  summary["steps_per_s"] = wall > 0 ? double(steps) / wall : 0.0;
  summary["stages"] = prof.summaryJson();
  summary["final"] = world.statsJson();
  summary["parameters"] = world.parameters().toJson();
  if (renderer) summary["gl_version"] = renderer->glVersion();
  std::ofstream(outDir + "/summary.json") << summary.dump(2) << '\n';

  if (!quiet) {
    std::printf("eddy run: %s, %lld steps in %.2f s (%.1f steps/s), %zu vortons, %d threads\n",
                scene.path.c_str(), steps, wall, summary["steps_per_s"].get<double>(), world.vortons().size(),
                parallel::threadCount());
    std::printf("%s", prof.summaryTable().c_str());
    std::printf("wrote %d frames, stats.jsonl and summary.json to %s\n", frames,
                std::filesystem::absolute(outDir).lexically_normal().c_str());
  }
  return 0;
}

}  // namespace eddy
