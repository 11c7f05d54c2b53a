// poisson (vortex-in-cell) velocity for N = 1e3 .. 1e6 vortons in a random blob (uniform in the unit ball,
// random vorticity, core radius = mean spacing: the roughest field, the hardest case for a grid), at 1 and
// 2 threads. Counters: relative RMS velocity error against `direct` on a 1000-target subsample, grid size,
// and the stage times of the last iteration. Args: N, threads, h / delta in hundredths (0 = default).
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>

#include "engine/parallel.h"
#include "sim/velocity/direct_solver.h"
#include "sim/velocity/poisson_solver.h"

namespace eddy {
namespace {

Vortons randomBlob(int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const float volume = float(4.0 / 3.0 * std::numbers::pi / n), radius = std::cbrt(volume);
  Vortons v;
  v.reserve(std::size_t(n));
  while (int(v.size()) < n) {
    const glm::vec3 x(u(rng), u(rng), u(rng));
    if (glm::dot(x, x) > 1.0f) continue;
    v.add(x, glm::vec3(u(rng), u(rng), u(rng)), radius, volume);
  }
  return v;
}

const Vortons& blob(int n) {
  static std::map<int, Vortons> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, randomBlob(n)).first;
  return it->second;
}

// Direct velocities at an evenly strided subsample of the vortons (computed once per N).
const std::vector<glm::vec3>& reference(int n, std::vector<glm::vec3>& targets) {
  static std::map<int, std::pair<std::vector<glm::vec3>, std::vector<glm::vec3>>> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    const Vortons& v = blob(n);
    std::vector<glm::vec3> at;
    const std::size_t stride = std::max<std::size_t>(1, v.size() / 1000);
    for (std::size_t i = 0; i < v.size(); i += stride) at.push_back(v.position[i]);
    std::vector<glm::vec3> u(at.size());
    parallel::setThreadCount(0);
    DirectSolver d;
    d.computeVelocity(v, at, u);
    it = cache.emplace(n, std::make_pair(at, u)).first;
  }
  targets = it->second.first;
  return it->second.second;
}

void BM_Poisson(benchmark::State& state) {
  const int n = int(state.range(0)), threads = int(state.range(1));
  const double factor = double(state.range(2)) / 100.0;
  const Vortons& v = blob(n);
  std::vector<glm::vec3> targets;
  const std::vector<glm::vec3>& want = reference(n, targets);
  parallel::setThreadCount(threads);
  PoissonSolver solver;
  VelocityOptions o;
  if (factor > 0) o.gridSpacing = float(factor * v.radius[0]);
  solver.configure(o);
  std::vector<glm::vec3> u(v.size());
  solver.computeVelocity(v, v.position, u);  // warm-up: builds plans and kernel spectra (reused after)
  for (auto _ : state) {
    solver.computeVelocity(v, v.position, u);
    benchmark::DoNotOptimize(u.data());
  }
  // Error on the subsample (same solver, same grid).
  std::vector<glm::vec3> got(targets.size());
  const auto t = solver.timings();
  solver.computeVelocity(v, v.position, u);
  const std::size_t stride = std::max<std::size_t>(1, v.size() / 1000);
  double e = 0, m = 0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(u[i * stride]) - glm::dvec3(want[i]);
    e += glm::dot(d, d);
    m += glm::dot(glm::dvec3(want[i]), glm::dvec3(want[i]));
  }
  state.counters["rel_rms_err"] = std::sqrt(e / m);
  state.counters["grid_n"] = double(solver.gridNx()) * solver.gridNy() * solver.gridNz();
  state.counters["h_over_delta"] = solver.gridSpacing() / solver.coreRadius();
  state.counters["splat_ms"] = t.splat;
  state.counters["fft_ms"] = t.fft;
  state.counters["interp_ms"] = t.interpolate;
  state.counters["vortons_per_s"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate);
  parallel::setThreadCount(0);
}

void args(benchmark::internal::Benchmark* b) {
  for (int n : {1000, 10000, 100000})
    for (int t : {1, 2}) b->Args({n, t, 0});  // default spacing
  b->Args({1000000, 2, 0});                   // default: coarsened until the padded grid fits 2^26 points
  for (int f : {30, 35, 40, 42, 45, 48, 50, 60, 80, 100, 120}) b->Args({10000, 2, f});  // error vs h / delta
  for (int n : {1000, 10000, 100000, 1000000})
    for (int t : {1, 2})
      b->Args({n, t, 80});  // coarse: h = 0.8 delta (the default grid for 1e6 exceeds 2^26)
}
BENCHMARK(BM_Poisson)->Apply(args)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace eddy
