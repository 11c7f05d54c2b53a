// Surface identification + Eikonal fill on the 6-blob field and a falling-drop field, 64^3..256^3.
// Each run is one LiquidSurface::compute (buffers reused, as per frame); counters give the identification and
// fill medians-by-mean in ms and ns per voxel. Args: field (0 = six blobs, 1 = drop), n, threads,
// band (0 = full grid, else maxDistance in cells), strategy index into LiquidSurface::strategies()
// (0 wavefront, 1 hyperplane, 2 serial, 3 feature_transform).
#include <map>
#include <memory>
#include <utility>

#include <benchmark/benchmark.h>

#include "engine/parallel.h"
#include "sim/surface/liquid_surface.h"
#include "tests/surface/surface_fields.h"

namespace {

using eddy::UniformGrid;

const UniformGrid<float>& field(int which, int n) {
  static std::map<std::pair<int, int>, std::unique_ptr<UniformGrid<float>>> cache;
  auto& slot = cache[{which, n}];
  if (!slot) {
    const eddy::GridGeometry g = eddy::testfields::cube(n);
    slot = std::make_unique<UniformGrid<float>>(which == 0 ? eddy::testfields::sixBlobs(g)
                                                           : eddy::testfields::fallingDrop(g));
  }
  return *slot;
}

void BM_Surface(benchmark::State& state) {
  const int which = int(state.range(0)), n = int(state.range(1)), threads = int(state.range(2));
  const int band = int(state.range(3));
  const auto names = eddy::LiquidSurface::strategies();
  const std::string strategy = names[std::size_t(state.range(4))];
  const UniformGrid<float>& density = field(which, n);
  eddy::parallel::setThreadCount(threads);
  eddy::SurfaceSettings s;
  s.threshold = 0.5f;
  s.strategy = strategy;
  if (band > 0) s.maxDistance = float(band) * density.spacing();
  eddy::LiquidSurface surface;
  UniformGrid<float> sdf;
  surface.compute(density, s, sdf);  // warm-up: allocates the buffers once
  double identify = 0, fill = 0;
  int rounds = 0;
  for (auto _ : state) {
    const eddy::SurfaceStats st = surface.compute(density, s, sdf);
    identify += st.identifyMs;
    fill += st.fillMs;
    rounds = st.iterations;
    benchmark::DoNotOptimize(sdf.data());
  }
  const double it = double(state.iterations()), voxels = double(density.size());
  state.counters["identify_ms"] = identify / it;
  state.counters["fill_ms"] = fill / it;
  state.counters["identify_ns_vox"] = identify / it * 1e6 / voxels;
  state.counters["fill_ns_vox"] = fill / it * 1e6 / voxels;
  state.counters["rounds"] = rounds;
  state.SetLabel(std::string(which == 0 ? "blobs6" : "drop") + "/" + strategy + (band ? "/band" : "/full"));
  eddy::parallel::setThreadCount(0);
}

void args(benchmark::internal::Benchmark* b) {
  for (int which : {0, 1})
    for (int n : {64, 128, 256})
      for (int band : {0, 4})
        for (int strategy : {0, 1, 3})  // wavefront, hyperplane, feature_transform
          for (int threads : {1, 2}) b->Args({which, n, threads, band, strategy});
}

BENCHMARK(BM_Surface)->Apply(args)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.1);

}  // namespace
