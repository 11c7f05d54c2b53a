// Velocity from vorticity: direct sum and treecode over a random blob of N vortons (core radius 1.5 spacing),
// evaluated at the vortons, at 1 and 2 threads (real time). Args: N, threads, core (0 Rosenhead-Moore,
// 1 Gaussian), gradient (0/1) [, theta x 100 for the treecode]. Counters: pairs_per_s (direct), error =
// relative RMS velocity error against the direct sum on a 1000-target subsample (treecode, computed once per
// setting), build_ms / near / far (treecode: tree build time, mean vortons summed directly per target, mean
// M2L translations per target leaf along its path from the root). BM_TreecodeSmooth: the same positions with
// smooth divergence-free vorticity. BM_TreecodeGrid65 is the article's point: 5e4 vortons evaluated on a 65^3
// grid of points.
#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include <benchmark/benchmark.h>

#include "engine/parallel.h"
#include "sim/velocity/direct_solver.h"
#include "sim/velocity/treecode_solver.h"
#include "tests/support/vorton_fields.h"

namespace {

using namespace eddy;

// n vortons: white-noise vorticity (field 0, a multipole method's worst case) or smooth (field 1).
const Vortons& blob(int n, int field = 0) {
  static std::map<std::pair<int, int>, Vortons> cache;
  auto it = cache.find({n, field});
  if (it == cache.end()) {
    it = cache
             .emplace(std::pair{n, field}, field == 0 ? eddy::testing::randomVortonBlob(n, 42)
                                                      : eddy::testing::smoothVortonBlob(n, 42))
             .first;
  }
  return it->second;
}

VelocityOptions options(CoreKind core, float theta = VelocityOptions{}.theta) {
  VelocityOptions o;
  o.core = core;
  o.theta = theta;
  return o;
}

void BM_Direct(benchmark::State& state) {
  const int n = int(state.range(0));
  parallel::setThreadCount(int(state.range(1)));
  const CoreKind core = CoreKind(state.range(2));
  const bool withGradient = state.range(3) != 0;
  const Vortons& v = blob(n);
  DirectSolver solver;
  solver.configure(options(core));
  std::vector<glm::vec3> u(v.size());
  std::vector<glm::mat3> g(withGradient ? v.size() : 0);
  for (auto _ : state) {
    solver.computeVelocity(v, v.position, u, g);
    benchmark::DoNotOptimize(u.data());
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(double(n) * double(n) * double(state.iterations()), benchmark::Counter::kIsRate);
  parallel::setThreadCount(0);
}

// Relative RMS error of the treecode velocity against the direct sum on every (n/1000)-th vorton.
double treecodeError(int n, int field, CoreKind core, float theta, std::span<const glm::vec3> treeVelocity,
                     std::span<const glm::vec3> at) {
  static std::map<std::tuple<int, int, int, float, std::size_t>, double> cache;
  const auto key = std::make_tuple(n, field, int(core), theta, at.size());
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const std::size_t stride = std::max<std::size_t>(1, at.size() / 1000);
  std::vector<glm::vec3> sample, ref, tree;
  for (std::size_t i = 0; i < at.size(); i += stride) {
    sample.push_back(at[i]);
    tree.push_back(treeVelocity[i]);
  }
  ref.resize(sample.size());
  DirectSolver d;
  d.configure(options(core));
  d.computeVelocity(blob(n, field), sample, ref);
  double num = 0, den = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const glm::dvec3 e = glm::dvec3(tree[i]) - glm::dvec3(ref[i]);
    num += glm::dot(e, e);
    den += glm::dot(glm::dvec3(ref[i]), glm::dvec3(ref[i]));
  }
  return cache[key] = std::sqrt(num / den);
}

void runTreecode(benchmark::State& state, int n, int field, std::span<const glm::vec3> at, CoreKind core,
                 bool withGradient, float theta) {
  const Vortons& v = blob(n, field);
  TreecodeSolver solver;
  solver.configure(options(core, theta));
  std::vector<glm::vec3> u(at.size());
  std::vector<glm::mat3> g(withGradient ? at.size() : 0);
  double build = 0;
  for (auto _ : state) {
    solver.computeVelocity(v, at, u, g);
    benchmark::DoNotOptimize(u.data());
    build += solver.stats().buildMs;
  }
  state.counters["error"] = treecodeError(n, field, core, theta, u, at);
  state.counters["build_ms"] = build / double(state.iterations());
  state.counters["near"] = solver.stats().nearPerTarget;
  state.counters["far"] = solver.stats().farPerTarget;
  parallel::setThreadCount(0);
}

void BM_Treecode(benchmark::State& state) {
  const int n = int(state.range(0));
  parallel::setThreadCount(int(state.range(1)));
  const float theta = state.range(4) > 0 ? float(state.range(4)) / 100.0f : VelocityOptions{}.theta;
  runTreecode(state, n, 0, blob(n).position, CoreKind(state.range(2)), state.range(3) != 0, theta);
}

// The same on smooth vorticity (Rosenhead-Moore). Args: N, threads, gradient, theta x 100 (0: default).
void BM_TreecodeSmooth(benchmark::State& state) {
  const int n = int(state.range(0));
  parallel::setThreadCount(int(state.range(1)));
  const float theta = state.range(3) > 0 ? float(state.range(3)) / 100.0f : VelocityOptions{}.theta;
  runTreecode(state, n, 1, blob(n, 1).position, CoreKind::RosenheadMoore, state.range(2) != 0, theta);
}

void BM_TreecodeGrid65(benchmark::State& state) {
  parallel::setThreadCount(int(state.range(0)));
  const int n = 50000, m = 65;
  static std::vector<glm::vec3> grid;
  if (grid.empty()) {
    for (int k = 0; k < m; ++k)
      for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) grid.push_back((glm::vec3(i, j, k) / float(m - 1) - 0.5f) * 1.1f);
  }
  runTreecode(state, n, 0, grid, CoreKind(state.range(1)), false, VelocityOptions{}.theta);
}

void directArgs(benchmark::internal::Benchmark* b) {
  for (int core : {0, 1})
    for (int grad : {0, 1})
      for (int threads : {1, 2})
        for (int n : {1000, 10000}) b->Args({n, threads, core, grad});
  for (int grad : {0, 1})
    for (int threads : {1, 2}) b->Args({100000, threads, 0, grad});
}

void treecodeArgs(benchmark::internal::Benchmark* b) {
  for (int core : {0, 1})
    for (int grad : {0, 1})
      for (int threads : {1, 2})
        for (int n : {1000, 10000, 50000, 100000}) b->Args({n, threads, core, grad, 0});
  for (int threads : {1, 2}) b->Args({1000000, threads, 0, 0, 0});
  for (int threads : {1, 2})
    for (int theta : {80, 70, 60, 55, 50, 40, 30}) b->Args({50000, threads, 0, 0, theta});
}

BENCHMARK(BM_Direct)->Apply(directArgs)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK(BM_Treecode)->Apply(treecodeArgs)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK(BM_TreecodeSmooth)
    ->ArgsProduct({{50000, 100000}, {1, 2}, {0, 1}, {0, 70, 80}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.3);
BENCHMARK(BM_TreecodeGrid65)->ArgsProduct({{1, 2}, {0, 1}})->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
