// Frame time of OffscreenRenderer (upload + raymarch + read-back) and SDF upload alone, for a 128^3 blob SDF
// seen like the default scene, after a warm-up frame (the first pays the shader JIT); and the same frame with
// a 128^3 smoke plume (and fire) on the SDF's lattice against the surface-only one. llvmpipe uses
// LP_NUM_THREADS threads: 2 unless the environment says otherwise.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <memory>

#include "engine/frame_view.h"
#include "engine/uniform_grid.h"
#include "render/offscreen_renderer.h"

namespace eddy {
namespace {

// A 128^3 grid over [-1, 1]^3 holding the distance to a drop: a sphere plus a smaller one blended in, clamped
// like the simulation's narrow band (5 cells).
const UniformGrid<float>& blobSdf() {
  static const UniformGrid<float> grid = [] {
    const int n = 128;
    GridGeometry g;
    g.shape = {n, n, n};
    g.origin = glm::vec3(-1.0f);
    g.spacing = 2.0f / float(n - 1);
    UniformGrid<float> sdf(g);
    const float band = 5.0f * g.spacing;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const glm::vec3 p = sdf.position(i, j, k);
          const float a = glm::length(p - glm::vec3(0.0f, 0.1f, 0.0f)) - 0.5f;
          const float b = glm::length(p - glm::vec3(0.35f, -0.4f, 0.2f)) - 0.3f;
          const float h = std::clamp(0.5f + 0.5f * (b - a) / 0.2f, 0.0f, 1.0f);  // smooth union
          const float d = b + (a - b) * h - 0.2f * h * (1.0f - h);
          sdf.at(i, j, k) = std::clamp(d, -band, band);
        }
    return sdf;
  }();
  return grid;
}

// A smoke plume rising beside the blob on the same 128^3 lattice: a Gaussian column (soot up to 1e-3 kg/m^3,
// optical depth ~1-3 across at the default extinction) whose radius grows with height, rippled, zero beyond
// 0.4 m of its axis so the march box is a part of the grid (about a third of the frame); and a hot core at
// its foot (up to 1700 K above ambient) for the fire variant.
struct Plume {
  UniformGrid<float> smoke, temperature;
};
const Plume& plume() {
  static const Plume p = [] {
    Plume out{UniformGrid<float>(blobSdf().geometry()), UniformGrid<float>(blobSdf().geometry())};
    const int n = blobSdf().nx();
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const glm::vec3 q = out.smoke.position(i, j, k);
          const float r = std::hypot(q.x + 0.55f, q.z + 0.2f), width = 0.1f + 0.1f * (q.y + 1.0f);
          const float ripple =
              1.0f + 0.4f * std::sin(9.0f * q.y + 5.0f * q.x) * std::cos(7.0f * q.z - 3.0f * q.y);
          const float rise = std::clamp((q.y + 0.75f) / 0.2f, 0.0f, 1.0f);
          const float c = 1e-3f * rise * ripple * std::exp(-(r * r) / (width * width));
          out.smoke.at(i, j, k) = r < 0.4f ? c : 0.0f;
          const float foot = (q.y + 0.7f) / 0.15f;
          out.temperature.at(i, j, k) = 1700.0f * std::exp(-(r * r) / 0.01f - foot * foot);
        }
    return out;
  }();
  return p;
}

FrameView blobFrame() {
  FrameView frame;
  frame.sdf = &blobSdf();
  frame.hasSurface = true;
  frame.sdfMaxDistance = 5.0f * blobSdf().spacing();
  return frame;
}

// CPU time of the whole process (llvmpipe's threads included): on a shared machine it moves less with other
// load than wall time does, and cpu_ms / LP_NUM_THREADS estimates the idle wall time.
double processCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

OffscreenRenderer& renderer() {
  static std::unique_ptr<OffscreenRenderer> r = [] {
    setenv("LP_NUM_THREADS", "2", 0);  // before the context exists; keeps a caller's choice
    return OffscreenRenderer::create(640, 360);
  }();
  return *r;
}

void BM_RenderFrame(benchmark::State& state) {
  RenderSettings settings;
  settings.width = int(state.range(0));
  settings.height = int(state.range(1));
  settings.refraction = state.range(2) != 0;
  settings.normalFilter = state.range(3) != 0 ? NormalFilter::Tricubic : NormalFilter::Trilinear;
  const FrameView frame = blobFrame();
  const Camera camera;  // the default camera: eye (0, 0.6, 3) looking at the origin
  OffscreenRenderer& r = renderer();
  r.render(frame, camera, settings);  // warm-up: shader JIT and resize
  double upload = 0.0, draw = 0.0, readback = 0.0;
  const double cpuStart = processCpuMs();
  for (auto _ : state) {
    Image image = r.render(frame, camera, settings);
    benchmark::DoNotOptimize(image.rgba.data());
    upload += r.lastTimings().uploadMs;
    draw += r.lastTimings().drawMs;
    readback += r.lastTimings().readbackMs;
  }
  const double n = double(state.iterations());
  state.counters["cpu_ms"] = (processCpuMs() - cpuStart) / n;
  state.counters["upload_ms"] = upload / n;
  state.counters["draw_ms"] = draw / n;
  state.counters["readback_ms"] = readback / n;
  state.counters["Mpix/s"] =
      benchmark::Counter(double(settings.width) * settings.height * n / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)
    ->ArgNames({"w", "h", "refraction", "tricubic"})
    ->Args({640, 360, 1, 1})
    ->Args({1280, 720, 1, 1})
    ->Args({640, 360, 1, 0})
    ->Args({1280, 720, 1, 0})
    ->Args({640, 360, 0, 1})
    ->Args({1280, 720, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// The default 640x360 frame of the blob with the plume's smoke (volume 1), smoke and fire (2), or neither (0,
// the surface-only frame of the same SDF, for the ratio); step4 is the volume step in quarter cells.
void BM_RenderVolume(benchmark::State& state) {
  RenderSettings settings;
  settings.volumeStep = float(state.range(1)) / 4.0f;
  FrameView frame = blobFrame();
  if (state.range(0) >= 1) frame.smoke = &plume().smoke;
  if (state.range(0) >= 2) frame.temperature = &plume().temperature;
  const Camera camera;
  OffscreenRenderer& r = renderer();
  r.render(frame, camera, settings);
  double upload = 0.0, draw = 0.0;
  const double cpuStart = processCpuMs();
  for (auto _ : state) {
    Image image = r.render(frame, camera, settings);
    benchmark::DoNotOptimize(image.rgba.data());
    upload += r.lastTimings().uploadMs;
    draw += r.lastTimings().drawMs;
  }
  const double n = double(state.iterations());
  state.counters["cpu_ms"] = (processCpuMs() - cpuStart) / n;
  state.counters["upload_ms"] = upload / n;
  state.counters["draw_ms"] = draw / n;
}
BENCHMARK(BM_RenderVolume)
    ->ArgNames({"volume", "step4"})
    ->Args({0, 4})
    ->Args({1, 4})
    ->Args({2, 4})
    ->Args({1, 6})
    ->Args({1, 8})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Sky and ground only (no surface): the floor under every frame.
void BM_RenderEmptyFrame(benchmark::State& state) {
  RenderSettings settings;
  OffscreenRenderer& r = renderer();
  r.render(FrameView{}, Camera{}, settings);
  const double cpuStart = processCpuMs();
  for (auto _ : state) benchmark::DoNotOptimize(r.render(FrameView{}, Camera{}, settings).rgba.data());
  state.counters["cpu_ms"] = (processCpuMs() - cpuStart) / double(state.iterations());
}
BENCHMARK(BM_RenderEmptyFrame)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

// Upload alone: a 1x1 frame makes the draw and read-back negligible, leaving the 128^3 float copy.
void BM_UploadSdf128(benchmark::State& state) {
  RenderSettings settings;
  settings.width = 1;
  settings.height = 1;
  const FrameView frame = blobFrame();
  OffscreenRenderer& r = renderer();
  r.render(frame, Camera{}, settings);
  double upload = 0.0;
  for (auto _ : state) {
    r.render(frame, Camera{}, settings);
    upload += r.lastTimings().uploadMs;
  }
  state.counters["upload_ms"] = upload / double(state.iterations());
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(blobSdf().size() * sizeof(float)));
}
BENCHMARK(BM_UploadSdf128)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

}  // namespace
}  // namespace eddy
