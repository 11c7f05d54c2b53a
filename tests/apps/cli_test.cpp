// The eddy CLI end to end: exit codes, files and the documented stats.jsonl fields.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/run_eddy.h"

#include "engine/image.h"
#include "engine/npy.h"

namespace fs = std::filesystem;

namespace {

using eddy_test::eddy;
using eddy_test::Result;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("eddy_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path dir_;
};

constexpr const char* kTinyScene = R"({
  "version": 1, "name": "tiny",
  "parameters": {"time.dt": 0.01, "grid.spacing": 0.03},
  "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.12, "density_excess": 200,
                "spacing": 0.04}],
  "camera": {"eye": [0, 0.2, 1.2], "target": [0, 0, 0]},
  "render": {"width": 96, "height": 64, "ground_height": -0.3}
})";

TEST_F(Cli, RunWritesFramesStatsAndSummaryWithTheDocumentedFields) {
  const std::string scene = write("tiny.json", kTinyScene);
  const std::string out = (dir_ / "out").string();
  const Result r = eddy("run " + scene + " --steps 4 --frames-every 2 --out " + out + " --threads 2");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("eikonal"), std::string::npos) << "timing table: " << r.output;
  for (const char* f :
       {"frame_00000.png", "frame_00002.png", "frame_00004.png", "stats.jsonl", "summary.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  }
  EXPECT_FALSE(fs::exists(fs::path(out) / "frame_00001.png"));
  const eddy::Image frame = eddy::readPng(out + "/frame_00004.png");
  EXPECT_EQ(frame.width, 96);
  EXPECT_EQ(frame.height, 64);

  std::ifstream in(out + "/stats.jsonl");
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["step"].get<int>(), lines);
    for (const char* k : {"step", "time", "dt", "vortons", "tracers", "stage_ms", "total_vorticity",
                          "linear_impulse", "angular_impulse", "kinetic_energy", "enstrophy", "max_vorticity",
                          "centroid", "liquid_volume", "sdf_ms"}) {
      EXPECT_TRUE(j.contains(k)) << k << " missing in " << line;
    }
    for (const char* k : {"total_vorticity", "linear_impulse", "angular_impulse", "centroid"}) {
      EXPECT_TRUE(j[k].is_array() && j[k].size() == 3) << k;
    }
    EXPECT_TRUE(j["stage_ms"].is_object());
    if (lines > 0) {
      for (const char* s : {"velocity", "vorticity", "advect", "splat", "identify", "eikonal"}) {
        EXPECT_TRUE(j["stage_ms"].contains(s)) << s;
      }
    }
    EXPECT_GT(j["liquid_volume"].get<double>(), 0.0);
    ++lines;
  }
  EXPECT_EQ(lines, 5);  // step 0 and 4 steps
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["steps"].get<int>(), 4);
  EXPECT_EQ(summary["frames"].get<int>(), 3);
  ASSERT_TRUE(summary["stages"].is_array());
  EXPECT_FALSE(summary["stages"].empty());
  EXPECT_TRUE(summary["stages"][0].contains("mean_ms"));
  // The step's stages, in the order World runs them.
  const std::vector<std::string> pipeline = summary["pipeline"];
  EXPECT_EQ(pipeline,
            (std::vector<std::string>{"integrate", "diffusion", "heat", "operations", "remesh", "walls",
                                      "buoyancy", "surface", "velocity", "diagnostics", "health"}));
}

TEST_F(Cli, SetOverridesAndSeedAreApplied) {
  const std::string scene = write("tiny.json", kTinyScene);
  const std::string out = (dir_ / "o").string();
  const Result r =
      eddy("run " + scene + " --steps 1 --frames-every 0 --quiet --set time.dt=0.004 --seed 9 --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(out + "/stats.jsonl");
  std::string l0, l1;
  std::getline(in, l0);
  std::getline(in, l1);
  EXPECT_NEAR(nlohmann::json::parse(l1)["dt"].get<double>(), 0.004, 1e-12);
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["seed"].get<int>(), 9);
}

// The seed drives the randomized emitters: the same seed gives the same run, another seed another one.
TEST_F(Cli, SeedDrivesTheRandomizedEmitters) {
  const std::string scene = write("jittered.json", R"({"version": 1,
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.05},
    "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.2, "spacing": 0.05,
                  "density_excess": 100, "jitter": 0.4}]})");
  auto firstStep = [&](int seed, const std::string& name) {
    const std::string out = (dir_ / name).string();
    const Result r = eddy("run " + scene + " --steps 1 --frames-every 0 --quiet --seed " +
                          std::to_string(seed) + " --out " + out);
    EXPECT_EQ(r.code, 0) << r.output;
    std::ifstream in(out + "/stats.jsonl");
    std::string l0, l1;
    std::getline(in, l0);
    std::getline(in, l1);
    const nlohmann::json j = nlohmann::json::parse(l1);
    return std::vector<double>{j["kinetic_energy"].get<double>(), j["enstrophy"].get<double>(),
                               j["centroid"][0].get<double>(), j["centroid"][2].get<double>()};
  };
  const std::vector<double> a = firstStep(9, "a"), b = firstStep(9, "b"), c = firstStep(10, "c");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST_F(Cli, MalformedSceneExits2NamingTheFile) {
  const std::string scene = write("broken.json", "{\n \"version\": 1,\n \"emitters\": [\n");
  const Result r = eddy("run " + scene + " --steps 1 --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("broken.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("malformed JSON"), std::string::npos) << r.output;
}

TEST_F(Cli, UnknownFieldExits2NamingTheField) {
  std::string text = kTinyScene;
  text.replace(text.find("\"spacing\": 0.04"), 15, "\"spacin\": 0.04");
  const std::string scene = write("typo.json", text);
  const Result r = eddy("run " + scene + " --steps 1 --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("typo.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("emitters[0].spacin"), std::string::npos) << r.output;
}

TEST_F(Cli, OutOfRangeValueExits2NamingFieldAndRange) {
  std::string text = kTinyScene;
  text.replace(text.find("\"time.dt\": 0.01"), 15, "\"time.dt\": 9.0");
  const std::string scene = write("range.json", text);
  const Result r = eddy("run " + scene + " --steps 1 --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("range.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("parameters.time.dt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[1e-05, 1] s"), std::string::npos) << r.output;
  const Result set = eddy("run " + write("ok.json", kTinyScene) + " --set grid.padding=-3 --frames-every 0");
  EXPECT_EQ(set.code, 2) << set.output;
  EXPECT_NE(set.output.find("grid.padding"), std::string::npos) << set.output;
}

TEST_F(Cli, MissingFileAndBadOptionsExit2) {
  Result r = eddy("run " + (dir_ / "nope.json").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("nope.json"), std::string::npos) << r.output;
  r = eddy("run " + write("ok.json", kTinyScene) + " --steps many");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--steps"), std::string::npos) << r.output;
  r = eddy("run " + write("ok.json", kTinyScene) + " --bogus");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(eddy("frobnicate").code, 2);
  EXPECT_EQ(eddy("").code, 2);
}

TEST_F(Cli, GridTooLargeIsAClearError) {
  const Result r =
      eddy("run " + write("ok.json", kTinyScene) + " --set grid.spacing=0.0001 --frames-every 0 --steps 1");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("grid.max_points"), std::string::npos) << r.output;
}

TEST_F(Cli, HelpDescribesEveryOption) {
  const Result top = eddy("--help");
  EXPECT_EQ(top.code, 0);
  for (const char* c : {"run", "render", "sdf"}) EXPECT_NE(top.output.find(c), std::string::npos);
  const Result run = eddy("run --help");
  EXPECT_EQ(run.code, 0);
  for (const char* o :
       {"--steps", "--out", "--frames-every", "--set", "--threads", "--seed", "--width", "--height"}) {
    EXPECT_NE(run.output.find(o), std::string::npos) << o;
  }
  const Result render = eddy("render --help");
  EXPECT_EQ(render.code, 0);
  for (const char* o : {"--step", "--out", "--width", "--height", "--view"}) {
    EXPECT_NE(render.output.find(o), std::string::npos) << o;
  }
  const Result sdf = eddy("sdf --help");
  EXPECT_EQ(sdf.code, 0);
  for (const char* o : {"--density", "--threshold", "--out", "--spacing", "--max-distance", "--strategy",
                        "--threads", "--repeat"}) {
    EXPECT_NE(sdf.output.find(o), std::string::npos) << o;
  }
}

TEST_F(Cli, RenderWritesOneFrame) {
  const std::string png = (dir_ / "one.png").string();
  const Result r =
      eddy("render " + write("ok.json", kTinyScene) + " --step 2 --out " + png + " --width 80 --height 50");
  ASSERT_EQ(r.code, 0) << r.output;
  const eddy::Image img = eddy::readPng(png);
  EXPECT_EQ(img.width, 80);
  EXPECT_EQ(img.height, 50);
}

TEST_F(Cli, SdfOfASphereDensity) {
  // density = 1 inside a sphere of radius 10 cells, smooth ramp; the SDF at the centre is about -10 h.
  const int n = 32;
  std::vector<float> d(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt(double((i - 16) * (i - 16) + (j - 16) * (j - 16) + (k - 16) * (k - 16)));
        d[std::size_t(i + n * (j + n * k))] = float(std::clamp(0.5 - (r - 10.0) / 3.0, 0.0, 1.0));
      }
  const std::string in = (dir_ / "d.npy").string(), out = (dir_ / "s.npy").string();
  eddy::writeNpy(in, {std::size_t(n), std::size_t(n), std::size_t(n)}, d.data());
  const Result r =
      eddy("sdf --density " + in + " --threshold 0.5 --out " + out + " --spacing 0.1 --repeat 2");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto line = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  for (const char* k : {"identify_ms", "fill_ms", "total_ms", "voxels", "threads", "strategy"}) {
    EXPECT_TRUE(line.contains(k)) << k;
  }
  EXPECT_EQ(line["voxels"].get<long long>(), n * n * n);
  const eddy::NpyArray sdf = eddy::readNpy(out);
  ASSERT_EQ(sdf.shape, (std::vector<std::size_t>{32, 32, 32}));
  EXPECT_NEAR(sdf.data[std::size_t(16 + n * (16 + n * 16))], -1.0f, 0.05f);
  EXPECT_NEAR(sdf.data[std::size_t(0)], std::sqrt(3.0f * 16 * 16) * 0.1f - 1.0f, 0.1f);
  // --inside light (the surface.inside name) and its synonym low: the sphere is a bubble, the sign flips.
  for (const char* light : {"light", "low"}) {
    const Result b =
        eddy("sdf --density " + in + " --threshold 0.5 --out " + out + " --spacing 0.1 --inside " + light);
    ASSERT_EQ(b.code, 0) << b.output;
    EXPECT_NEAR(eddy::readNpy(out).data[std::size_t(16 + n * (16 + n * 16))], 1.0f, 0.05f) << light;
  }
  const Result bad = eddy("sdf --density " + in + " --threshold 0.5 --out " + out + " --strategy nonsense");
  EXPECT_EQ(bad.code, 2) << bad.output;
  const Result badInside = eddy("sdf --density " + in + " --threshold 0.5 --out " + out + " --inside up");
  EXPECT_EQ(badInside.code, 2) << badInside.output;
  EXPECT_NE(badInside.output.find("dense or light"), std::string::npos) << badInside.output;
}

}  // namespace
