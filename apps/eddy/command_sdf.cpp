#include "apps/eddy/command_sdf.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/eddy/cli.h"
#include "engine/error.h"
#include "engine/npy.h"
#include "engine/parallel.h"
#include "sim/surface/liquid_surface.h"

namespace eddy {
namespace {

constexpr const char* kSdfHelp = R"(usage: eddy sdf --density IN.npy --threshold T --out OUT.npy [options]

Turns a density grid into the signed distance field of its iso-surface (negative inside) and times it.
Input and output: NumPy .npy, float32, C order, shape (nz, ny, nx), x fastest (1-D and 2-D arrays are read as
(1, 1, nx) and (1, ny, nx)). Prints one JSON line: the medians identify_ms, fill_ms, total_ms over the repeats,
voxels, threads, strategy, has_surface, iterations, pinned.

options:
  --density IN.npy   the density grid (required)
  --threshold T      density on the surface, a finite number (required)
  --out OUT.npy      where to write the SDF (required)
  --spacing H        cell size in world units, (0, 1e30] (default 1)
  --max-distance D   clamp |sdf| to D world units, (0, inf]; "inf" = unbounded (default inf)
  --inside low       the liquid is where density is below T (a bubble); default: above T ("high")
  --strategy NAME    distance fill: STRATEGIES (default feature_transform)
  --block-size B     block edge in points for the fill, [2, 256] (default 16)
  --first-order      plain first-order Godunov fill instead of closest-point propagation
  --threads N        worker threads, [0, 1024]; 0 = all cores (default 0)
  --repeat K         run K times and report medians, [1, 10000] (default 1)
  --help             this text
)";

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

int runSdfCommand(const std::vector<std::string>& argv) {
  cli::Args a(argv);
  std::string densityPath, outPath;
  bool haveThreshold = false;
  SurfaceSettings settings;
  double spacing = 1.0;
  int threads = 0;
  long long repeat = 1;
  while (!a.done()) {
    const std::string arg = a.next();
    if (arg == "--help" || arg == "-h") {
      std::string help = kSdfHelp;
      help.replace(help.find("STRATEGIES"), 10, joined(LiquidSurface::strategies()));
      std::cout << help;
      return 0;
    } else if (arg == "--density") {
      densityPath = a.value(arg);
    } else if (arg == "--threshold") {
      settings.threshold = float(a.number(arg, -double(std::numeric_limits<float>::max()),
                                          double(std::numeric_limits<float>::max())));
      haveThreshold = true;
    } else if (arg == "--out") {
      outPath = a.value(arg);
    } else if (arg == "--spacing") {
      spacing = a.number(arg, 0.0, 1e30);
      if (!(spacing > 0.0)) throw InputError(describe("", arg, "must be in (0, 1e30]"));
    } else if (arg == "--max-distance") {
      const double d = a.number(arg, 0.0, std::numeric_limits<double>::infinity());
      if (!(d > 0.0)) throw InputError(describe("", arg, "must be in (0, inf]"));
      settings.maxDistance = std::isinf(d) ? std::numeric_limits<float>::infinity() : float(d);
    } else if (arg == "--inside") {
      const std::string v = a.value(arg);
      if (v != "high" && v != "low") throw InputError(describe("", arg, "'" + v + "' must be high or low"));
      settings.liquidIsDense = v == "high";
    } else if (arg == "--strategy") {
      settings.strategy = a.value(arg);
      const auto names = LiquidSurface::strategies();
      if (std::find(names.begin(), names.end(), settings.strategy) == names.end())
        throw InputError(
            describe("", arg, "unknown strategy '" + settings.strategy + "'; known: " + joined(names)));
    } else if (arg == "--block-size") {
      settings.blockSize = int(a.integer(arg, 2, 256));
    } else if (arg == "--first-order") {
      settings.closestPoint = false;
    } else if (arg == "--threads") {
      threads = int(a.integer(arg, 0, 1024));
    } else if (arg == "--repeat") {
      repeat = a.integer(arg, 1, 10000);
    } else {
      throw InputError(describe("", arg, "unknown option (see eddy sdf --help)"));
    }
  }
  if (densityPath.empty()) throw InputError(describe("", "--density", "is required (a float32 .npy file)"));
  if (!haveThreshold) throw InputError(describe("", "--threshold", "is required (a finite number)"));
  if (outPath.empty()) throw InputError(describe("", "--out", "is required (the .npy file to write)"));

  parallel::setThreadCount(threads);
  const UniformGrid<float> density = readNpyGrid(densityPath, float(spacing));
  if (density.empty()) throw InputError(describe(densityPath, "shape", "the array holds no values"));

  LiquidSurface surface;
  UniformGrid<float> sdf;
  std::vector<double> identify, fill, total;
  SurfaceStats stats;
  for (long long r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      stats = surface.compute(density, settings, sdf);
    } catch (const InputError& e) {
      throw InputError(describe(densityPath, "", e.what()));
    }
    total.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    identify.push_back(stats.identifyMs);
    fill.push_back(stats.fillMs);
  }
  writeNpyGrid(outPath, sdf);

  nlohmann::json j;
  j["identify_ms"] = median(identify);
  j["fill_ms"] = median(fill);
  j["total_ms"] = median(total);
  j["voxels"] = density.size();
  j["threads"] = parallel::threadCount();
  j["strategy"] = settings.strategy;
  j["has_surface"] = stats.hasSurface;
  j["iterations"] = stats.iterations;
  j["pinned"] = stats.pinned;
  j["repeat"] = repeat;
  std::cout << j.dump() << std::endl;
  return 0;
}

}  // namespace eddy
