// eddy run's outputs end to end: checkpoints (a run resumed from one writes the stats lines and frames the
// uninterrupted run writes), the interrupt's checkpoint, a corrupt checkpoint, and the exports (mesh, vdb,
// particles, mp4) as files other tools read.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/export/mesh.h"
#include "engine/export/mesh_io.h"
#include "tests/apps/run_eddy.h"
#include "tests/apps/run_folders.h"

namespace fs = std::filesystem;

namespace {

using eddy_test::bytesOf;
using eddy_test::eddy;
using eddy_test::expectSameRun;
using eddy_test::lines;
using eddy_test::Outputs;
using eddy_test::Result;

bool contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

// A small scene with every kind of carried state: a dense ball (buoyancy), randomized emission of vortons
// and tracers, kills and a sponge.
constexpr const char* kBusyScene = R"({
  "version": 1, "name": "busy",
  "parameters": {"time.dt": 0.01, "grid.spacing": 0.03, "remesh.period": 5, "tracers.velocity": "grid"},
  "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.12, "density_excess": 200,
                "spacing": 0.04}],
  "operations": [
    {"type": "emit", "target": "vortons", "shape": "sphere", "center": [0.1, 0.1, 0], "radius": 0.05,
     "rate": 500, "template": {"vorticity": [0, 0, 2], "density_excess": 50, "core_radius": 0.03},
     "spread": {"vorticity": [1, 1, 1]}},
    {"type": "emit", "target": "tracers", "shape": "box", "center": [0, 0.1, 0], "size": [0.3, 0.2, 0.3],
     "rate": 2000, "count": 100},
    {"type": "kill_age", "target": "tracers", "max_age": 0.1}],
  "camera": {"eye": [0, 0.2, 1.2], "target": [0, 0, 0]},
  "render": {"width": 64, "height": 48, "ground_height": -0.3}
})";

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(EDDY_EXECUTABLE));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(EDDY_EXECUTABLE, argv.data());
    _exit(127);
  }
  return pid;
}

std::string textOf(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// SIGTERM at a random step: complete stats lines, a summary, and a checkpoint that --resume continues to
// the uninterrupted run's result.
TEST_F(Outputs, InterruptWritesACheckpointThatResumesToTheSameRun) {
  const std::string scene = write("busy.json", kBusyScene);
  const int steps = 60;
  const std::string straight = out("straight"), cut = out("cut");
  Result r = eddy("run " + scene + " --steps " + std::to_string(steps) + " --frames-every 7 --quiet --out " +
                  straight);
  ASSERT_EQ(r.code, 0) << r.output;
  std::mt19937 rng(std::random_device{}());
  const std::size_t at = 3 + rng() % 30;  // stats lines on disk before the signal
  const pid_t pid = spawn(
      {"run", scene, "--steps", std::to_string(steps), "--frames-every", "7", "--out", cut}, out("log.txt"));
  const auto t0 = std::chrono::steady_clock::now();
  while (lines(cut + "/stats.jsonl").size() < at &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const std::string log = textOf(out("log.txt"));
  ASSERT_TRUE(WIFEXITED(status)) << log;
  if (WEXITSTATUS(status) == 0) GTEST_SKIP() << "the run finished before the signal arrived";
  ASSERT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << log;
  const auto summary = nlohmann::json::parse(std::ifstream(cut + "/summary.json"));
  ASSERT_EQ(summary["status"], "interrupted");
  const std::string checkpoint = summary["checkpoint"].get<std::string>();
  const long long done = summary["steps"].get<long long>();
  EXPECT_TRUE(contains(log, "--resume " + checkpoint)) << log;
  EXPECT_EQ(lines(cut + "/stats.jsonl").size(), std::size_t(done + 1));
  r = eddy("run --resume " + checkpoint + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  expectSameRun(straight, cut, steps);
  std::printf("SIGTERM after step %lld of %d; resumed to the same %d steps\n", done, steps, steps);
}

TEST_F(Outputs, CorruptTruncatedOrForeignCheckpointsExit2SayingWhy) {
  const std::string scene = write("busy.json", kBusyScene);
  const std::string run = out("run");
  Result r = eddy("run " + scene + " --steps 4 --frames-every 0 --checkpoint-every 4 --quiet --out " + run);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string good = bytesOf(run + "/checkpoints/checkpoint_00004.ckpt");
  ASSERT_GT(good.size(), 100u);
  auto attempt = [&](const std::string& bytes) {
    const std::string path = write("bad.ckpt", bytes);
    return eddy("run --resume " + path + " --steps 6 --out " + out("again"));
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  r = attempt(flipped);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "bad.ckpt") && contains(r.output, "corrupt")) << r.output;
  r = attempt(good.substr(0, good.size() - 10));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "truncated")) << r.output;
  std::string version = good;
  version[8] = 7;
  r = attempt(version);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "format 7")) << r.output;
  r = attempt("{\"version\": 1, \"name\": \"a scene file given where a checkpoint belongs\"}");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "not an Eddy checkpoint")) << r.output;
  r = eddy("run --resume " + out("missing.ckpt"));
  EXPECT_EQ(r.code, 2) << r.output;
  r = eddy("run " + scene + " --resume " + run + "/checkpoints/checkpoint_00004.ckpt");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--resume")) << r.output;
  // The good one still resumes.
  r = eddy("run --resume " + run + "/checkpoints/checkpoint_00004.ckpt --steps 6 --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(lines(run + "/stats.jsonl").size(), 7u);
}

bool haveFfmpeg() {
  return std::system("ffmpeg -version >/dev/null 2>&1") == 0 &&
         std::system("ffprobe -version >/dev/null 2>&1") == 0;
}

std::string capture(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, p)) out.append(buffer, n);
  pclose(p);
  return out;
}

long long videoFrames(const std::string& path) {
  const std::string json = capture(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames,codec_name -of json '" +
      path + "'");
  const auto j = nlohmann::json::parse(json, nullptr, false);
  if (!j.contains("streams") || j["streams"].empty()) return -1;
  if (j["streams"][0]["codec_name"] != "h264") return -2;
  return std::stoll(j["streams"][0]["nb_read_frames"].get<std::string>());
}

// Frame `k` of a video as RGBA bytes.
std::string decodedFrame(const std::string& path, int k) {
  return capture("ffmpeg -v error -i '" + path + "' -vf 'select=eq(n\\," + std::to_string(k) +
                 ")' -vframes 1 -f rawvideo -pix_fmt rgba -");
}

double psnr(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || a.empty()) return 0.0;
  double se = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i % 4 == 3) continue;  // alpha
    const double d = double(std::uint8_t(a[i])) - double(std::uint8_t(b[i]));
    se += d * d;
    ++n;
  }
  return se == 0.0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

void expectNoTemporaryFiles(const std::string& folder) {
  for (const auto& e : fs::recursive_directory_iterator(folder))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// Every export, every 2 steps: files other tools read, their sizes in summary.json, no temporary left.
TEST_F(Outputs, ExportsWriteMeshVdbParticlesAndVideo) {
  // The scene asks for OBJ beside PLY; --export picks the kinds and keeps the scene's settings.
  std::string text = kBusyScene;
  text.replace(
      text.find("\"name\": \"busy\","), 15,
      "\"name\": \"busy\", \"outputs\": {\"every\": 3, \"mesh\": {\"formats\": [\"ply\", \"obj\"]}},");
  const std::string scene = write("busy.json", text);
  const std::string run = out("run");
  const bool video = haveFfmpeg();
  const std::string kinds = video ? "vdb,mesh,particles,mp4" : "vdb,mesh,particles";
  Result r = eddy("run " + scene + " --steps 6 --frames-every 0 --export " + kinds +
                  " --export-every 2 --quiet --out " + run);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto stats = lines(run + "/stats.jsonl");
  ASSERT_EQ(stats.size(), 7u);
  for (int step = 0; step <= 6; step += 2) {
    char name[32];
    std::snprintf(name, sizeof name, "%05d", step);
    const eddy::TriangleMesh mesh = eddy::readPly(run + "/mesh/surface_" + name + ".ply");
    const eddy::MeshTopology t = eddy::analyzeTopology(mesh);
    EXPECT_TRUE(t.closed && t.consistentlyOriented) << "step " << step;
    EXPECT_EQ(t.euler, 2) << "step " << step;  // the ball's surface, one sphere
    EXPECT_GT(eddy::enclosedVolume(mesh), 0.0);
    EXPECT_TRUE(fs::exists(run + "/mesh/surface_" + std::string(name) + ".obj"));
    EXPECT_TRUE(fs::exists(run + "/vdb/fluid_" + std::string(name) + ".vdb"));
    const eddy::PlyPoints vortons =
        eddy::readPointsPly(run + "/particles/vortons_" + std::string(name) + ".ply");
    EXPECT_EQ(vortons.count, nlohmann::json::parse(stats[step])["vortons"].get<std::size_t>());
    EXPECT_EQ(vortons.properties.front(), "x");
    const eddy::PlyPoints tracers =
        eddy::readPointsPly(run + "/particles/tracers_" + std::string(name) + ".ply");
    EXPECT_EQ(tracers.count, nlohmann::json::parse(stats[step])["tracers"].get<std::size_t>());
    EXPECT_FALSE(fs::exists(run + "/mesh/surface_00001.ply"));
  }
  const auto summary = nlohmann::json::parse(std::ifstream(run + "/summary.json"));
  EXPECT_EQ(summary["exports"]["mesh"]["files"], 8);
  EXPECT_EQ(summary["exports"]["vdb"]["files"], 4);
  EXPECT_EQ(summary["exports"]["particles"]["files"], 8);
  EXPECT_GT(summary["exports"]["vdb"]["bytes"].get<long long>(), 0);
  if (video) {
    EXPECT_EQ(videoFrames(run + "/video.mp4"), 4);
    EXPECT_EQ(summary["exports"]["mp4"]["frames"], 4);
  }
  expectNoTemporaryFiles(run);
}

// The video of a resumed run is the whole run's: the part before the checkpoint, then the new frames.
TEST_F(Outputs, ResumedVideoContinuesTheEarlierOne) {
  if (!haveFfmpeg()) GTEST_SKIP() << "ffmpeg and ffprobe are not installed";
  const std::string scene = write("busy.json", kBusyScene);
  const std::string straight = out("straight"), split = out("split");
  Result r = eddy("run " + scene + " --steps 10 --frames-every 0 --export mp4 --quiet --out " + straight);
  ASSERT_EQ(r.code, 0) << r.output;
  r = eddy("run " + scene + " --steps 7 --frames-every 0 --export mp4 --checkpoint-every 5 --quiet --out " +
           split);
  ASSERT_EQ(r.code, 0) << r.output;
  // Resumed from step 5: the earlier video's frames 6 and 7 are dropped, steps 6 to 10 appended.
  r = eddy("run --resume " + split + "/checkpoints/checkpoint_00005.ckpt --steps 10 --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(videoFrames(split + "/video.mp4"), 11);
  double worst = 99.0;
  for (int k : {2, 5, 6, 9})
    worst = std::min(worst,
                     psnr(decodedFrame(straight + "/video.mp4", k), decodedFrame(split + "/video.mp4", k)));
  std::printf("resumed video: 11 frames, worst PSNR against the uninterrupted run's %.1f dB\n", worst);
  EXPECT_GE(worst, 35.0);
  expectNoTemporaryFiles(split);
}

// A scene with heat, smoke and fire adds its volume fields to the VDB, and its particles carry them.
TEST_F(Outputs, VdbOfAFireHoldsTemperatureSmokeAndFlameGrids) {
  const std::string scene = write("fire.json", R"({"version": 1, "name": "fire",
    "parameters": {"time.dt": 0.005, "fluid.ambient_density": 1.2, "grid.spacing": 0.04},
    "emitters": [{"type": "explosion", "center": [0, 0, 0], "radius": 0.1, "fuel": 0.03, "temperature": 400,
                  "smoke": 0.01, "spacing": 0.04, "halo": 1}]})");
  const std::string run = out("fire");
  Result r = eddy("run " + scene + " --steps 1 --frames-every 0 --export vdb,particles --quiet --out " + run);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string vdb = bytesOf(run + "/vdb/fluid_00001.vdb");
  for (const char* grid : {"surface", "density", "temperature", "smoke", "flame"})
    EXPECT_NE(vdb.find(grid), std::string::npos) << "no grid named " << grid;
  const std::string ply = bytesOf(run + "/particles/vortons_00001.ply");
  for (const char* field :
       {"property float temperature", "property float fuel", "property float smoke", "property float flame"})
    EXPECT_NE(ply.find(field), std::string::npos) << field;
}

TEST_F(Outputs, ExportOfAnSdfFileWritesMeshAndVdb) {
  // An exact sphere SDF of radius 0.3 on a 40^3 grid of spacing 0.02, written as .npy by hand.
  const int n = 40;
  const float h = 0.02f;
  std::vector<float> values(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const float x = i * h - 0.39f, y = j * h - 0.39f, z = k * h - 0.39f;
        values[std::size_t(i) + n * (std::size_t(j) + n * std::size_t(k))] =
            std::sqrt(x * x + y * y + z * z) - 0.3f;
      }
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (40, 40, 40), }";
  while ((10 + header.size() + 1) % 64) header += ' ';
  header += '\n';
  std::string npy = "\x93NUMPY";
  npy += char(1);
  npy += char(0);
  npy += char(header.size() & 0xff);
  npy += char(header.size() >> 8);
  npy += header;
  npy.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
  const std::string sdf = write("sphere.npy", npy);
  Result r = eddy("export --sdf " + sdf + " --spacing 0.02 --origin -0.39,-0.39,-0.39 --mesh " +
                  out("s.ply") + " --mesh " + out("s.obj") + " --vdb " + out("s.vdb"));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto report = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_TRUE(report["closed"].get<bool>());
  EXPECT_EQ(report["euler"], 2);
  const double exact = 4.0 / 3.0 * 3.14159265358979 * 0.3 * 0.3 * 0.3;
  EXPECT_NEAR(report["volume"].get<double>(), exact, 0.01 * exact);
  EXPECT_TRUE(fs::exists(out("s.ply")) && fs::exists(out("s.obj")) && fs::exists(out("s.vdb")));
  EXPECT_EQ(bytesOf(out("s.vdb")).substr(0, 4), std::string("\x20\x42\x44\x56", 4));  // OpenVDB's magic
  r = eddy("export --sdf " + sdf + " --mesh " + out("s.stl"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, ".ply or .obj")) << r.output;
  r = eddy("export --sdf " + out("missing.npy") + " --mesh " + out("s.ply"));
  EXPECT_EQ(r.code, 2) << r.output;
}

}  // namespace
