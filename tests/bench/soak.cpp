// soak: runs a scene for many steps (no rendering) and samples its health into a CSV, one row every K steps:
// step, time, dt, vortons, kinetic energy, buoyancy work, enstrophy, max |omega|, the divergence ratio before
// the last projection, grid points, resident memory and the wall time per step. Not a ctest test: the
// scripts/soak driver runs it for every shipped scene and plots the CSVs.
//   soak SCENE.json STEPS OUT.csv [--every K] [--set key=value]...
// Exit codes as eddy's: 0 done, 1 the run went bad (the message names the step and stage), 2 bad input.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/world.h"

namespace {

double residentMiB() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return double(resident) * 4096.0 / (1024.0 * 1024.0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: soak SCENE.json STEPS OUT.csv [--every K] [--set key=value]...\n");
    return 2;
  }
  const std::string scenePath = argv[1], outPath = argv[3];
  const long steps = std::atol(argv[2]);
  long every = 10;
  std::vector<std::string> overrides;
  for (int i = 4; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--every") every = std::max(1L, std::atol(argv[i + 1]));
    else if (a == "--set") overrides.push_back(argv[i + 1]);
  }
  std::FILE* out = std::fopen(outPath.c_str(), "w");
  if (!out) {
    std::fprintf(stderr, "soak: cannot write %s\n", outPath.c_str());
    return 1;
  }
  std::fprintf(out, "step,time,dt,vortons,kinetic_energy,buoyancy_work,enstrophy,max_vorticity,divergence,"
                    "grid_points,rss_mib,ms_per_step\n");
  try {
    eddy::World w;
    w.load(eddy::loadSceneFile(scenePath), 1, overrides);
    auto last = std::chrono::steady_clock::now();
    long lastStep = 0;
    for (long n = 0; n <= steps; ++n) {
      if (n > 0) w.step();
      if (n % every != 0 && n != steps) continue;
      const auto now = std::chrono::steady_clock::now();
      const double ms = n > lastStep ? std::chrono::duration<double, std::milli>(now - last).count() /
                                           double(n - lastStep)
                                     : 0.0;
      last = now;
      lastStep = n;
      const eddy::StepStats& s = w.stats();
      const auto& g = s.gridShape;
      std::fprintf(out, "%ld,%.6g,%.6g,%zu,%.8g,%.8g,%.8g,%.8g,%.4g,%lld,%.1f,%.3f\n", n, s.time, s.dt,
                   w.vortons().size(), s.diagnostics.kineticEnergy, s.buoyancyWork, s.diagnostics.enstrophy,
                   s.diagnostics.maxVorticity, s.divergenceBefore,
                   (long long)g.nx * (long long)g.ny * (long long)g.nz, residentMiB(), ms);
      std::fflush(out);
      if (n % (every * 100) == 0)
        std::fprintf(stderr, "soak %s: step %ld, t = %.2f s, %zu vortons, %.1f ms/step\n", scenePath.c_str(), n,
                     s.time, w.vortons().size(), ms);
    }
  } catch (const eddy::InputError& e) {
    std::fprintf(stderr, "soak: error: %s\n", e.what());
    return 2;
  } catch (const eddy::SimulationError& e) {
    std::fprintf(stderr, "soak: error: %s\n", e.what());
    return 1;
  }
  std::fclose(out);
  return 0;
}
