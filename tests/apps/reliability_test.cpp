// The eddy CLI's contract under hostile input, failed writes and interrupts: every case exits 0, 1, 2 or
// 128 + signal as documented, with a message naming the file, field or limit, and keeps every completed step.
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/run_eddy.h"

namespace fs = std::filesystem;

namespace {

using eddy_test::eddy;
using eddy_test::Result;

bool contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

constexpr const char* kTinyScene = R"({
  "version": 1, "name": "tiny",
  "parameters": {"time.dt": 0.01, "grid.spacing": 0.03},
  "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.12, "density_excess": 200,
                "spacing": 0.04}]
})";

class Reliability : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("eddy_rel_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string out(const std::string& name = "out") const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(Reliability, DeepNestingExits2) {
  Result r = eddy("run " + write("deep.json", std::string(50000, '[')) + " --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "deep.json") && contains(r.output, "nested deeper")) << r.output;
  std::string objects;
  for (int i = 0; i < 50000; ++i) objects += "{\"a\":";
  r = eddy("run " + write("objects.json", objects) + " --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  r = eddy("run " +
           write("camera.json", "{\"version\": 1, \"camera\": {\"eye\": " + std::string(1000000, '[') +
                                    std::string(1000000, ']') + "}}") +
           " --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "camera.eye")) << r.output;
  r = eddy("run " + write("ok.json", kTinyScene) +
           " --frames-every 0 --set time.dt=" + std::string(60000, '[') + std::string(60000, ']'));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--set") && contains(r.output, "time.dt")) << r.output;
}

TEST_F(Reliability, FixedGridWhosePointCountWouldWrapExits2NamingTheLimit) {
  // Every value in range; the point count used to wrap to 688,259 and crash in the splat.
  const std::string scene = write("fixed.json", R"({"version": 1, "parameters": {
      "grid.mode": "fixed", "grid.spacing": 0.0001220703125,
      "grid.max": [2046.640869140625, 2045.20458984375, 7.00830078125]},
    "emitters": [{"type": "density_ball", "center": [1, 1, 1], "radius": 0.1, "density_excess": 1,
                  "spacing": 0.05}]})");
  const Result r = eddy("run " + scene + " --steps 1 --frames-every 0 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "fixed.json") && contains(r.output, "grid.max_points") &&
              contains(r.output, "16774275 x 16762509 x 65605"))
      << r.output;
}

TEST_F(Reliability, OverflowingNumberExits2NamingTheField) {
  std::string text = kTinyScene;
  text.replace(text.find("\"radius\": 0.12"), 14, "\"radius\": 1e400");
  const Result r = eddy("run " + write("big.json", text) + " --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "big.json: field 'emitters[0].radius'")) << r.output;
}

TEST_F(Reliability, GridTooLargeNamesTheLimitAndWhereEachValueCameFrom) {
  const Result r = eddy("run " + write("ok.json", kTinyScene) +
                        " --set grid.spacing=0.0001 --frames-every 0 --steps 1 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  for (const char* s : {"ok.json", "field 'grid.max_points'", "from --set grid.spacing=0.0001",
                        "grid.max_points = 33554432 points (default)", "raise grid.max_points"})
    EXPECT_TRUE(contains(r.output, s)) << s << " in " << r.output;
}

TEST_F(Reliability, VortonsSpreadTooFarExit2NamingStageStepAndLimit) {
  const std::string scene = write("far.json", R"({"version": 1, "parameters": {"grid.spacing": 0.001},
    "emitters": [
      {"type": "density_ball", "center": [-1000, 0, 0], "radius": 0.01, "density_excess": 1, "spacing": 0.005},
      {"type": "density_ball", "center": [1000, 0, 0], "radius": 0.01, "density_excess": 1, "spacing": 0.005}]})");
  const Result r = eddy("run " + scene + " --steps 1 --frames-every 0 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  for (const char* s : {"far.json", "step 0", "stage splat", "grid.max_points", "(from "})
    EXPECT_TRUE(contains(r.output, s)) << s << " in " << r.output;
}

// A .npy file: magic, version, header length, header (padded to 64 bytes unless `length` is given), data.
std::string npy(const std::string& header, std::size_t dataBytes = 0, int major = 1,
                std::uint32_t length = 0) {
  std::string h = header;
  const std::size_t prefix = major == 1 ? 10 : 12;
  if (!length) {
    h.append((64 - (prefix + h.size() + 1) % 64) % 64, ' ');
    h += '\n';
  }
  const std::uint32_t len = length ? length : std::uint32_t(h.size());
  std::string f = std::string("\x93NUMPY") + char(major) + '\0' + char(len & 0xff) + char((len >> 8) & 0xff);
  if (major != 1) f += std::string() + char((len >> 16) & 0xff) + char(len >> 24);
  return f + h + std::string(dataBytes, '\0');
}

std::string shapeHeader(const std::string& shape) {
  return "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
}

TEST_F(Reliability, BadNpyFilesExit2Quickly) {
  std::string longShape = "(";
  for (int i = 0; i < 21000; ++i) longShape += "1,";
  longShape += ")";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {npy(shapeHeader(longShape)), "more than 32 dimensions"},
      {npy(shapeHeader("('a',4,4)"), 256), "shape"},
      {npy(shapeHeader("(2^64,4,4)"), 256), "shape"},
      {npy(shapeHeader("(1234567890123456789012345678901234567890,4,4)"), 256), "too large"},
      {npy(shapeHeader("(1.5,4,4)"), 256), "shape"},
      {npy(shapeHeader("(1024,1024,1024)")), "truncated data"},
      {npy("", 0, 2, 0xFFFFFFF0u), "header"},
      {npy(shapeHeader("(100000,100000,100000)")), "truncated data"},
  };
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string in = write("bad" + std::to_string(i) + ".npy", cases[i].first);
    const Result r = eddy("sdf --density " + in + " --threshold 0.5 --out " + out("o.npy"));
    EXPECT_EQ(r.code, 2) << i << ": " << r.output;
    EXPECT_TRUE(contains(r.output, in) && contains(r.output, cases[i].second)) << i << ": " << r.output;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST_F(Reliability, FailedWritesExit1NamingTheFile) {
  const std::string scene = write("ok.json", kTinyScene);
  // summary.json is a directory.
  fs::create_directories(fs::path(out("a")) / "summary.json");
  Result r = eddy("run " + scene + " --steps 2 --frames-every 0 --out " + out("a"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "summary.json")) << r.output;
  if (fs::exists("/dev/full")) {
    for (const char* f : {"stats.jsonl", "summary.json"}) {
      fs::create_directories(out(f));
      fs::create_symlink("/dev/full", fs::path(out(f)) / f);
      r = eddy("run " + scene + " --steps 2 --frames-every 0 --out " + out(f));
      EXPECT_EQ(r.code, 1) << f << ": " << r.output;
      EXPECT_TRUE(contains(r.output, f) && contains(r.output, "write failed")) << r.output;
      EXPECT_FALSE(contains(r.output, "wrote")) << r.output;
    }
  }
  // The output folder cannot be created.
  r = eddy("run " + scene + " --steps 1 --frames-every 0 --out " + scene + "/sub");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "--out")) << r.output;
}

// Runs eddy with `args` in the background; returns its pid (stdout and stderr to `log`).
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(EDDY_EXECUTABLE));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(EDDY_EXECUTABLE, argv.data());
    _exit(127);
  }
  return pid;
}

std::vector<std::string> lines(const std::string& path) {
  std::vector<std::string> l;
  std::ifstream in(path);
  for (std::string s; std::getline(in, s);) l.push_back(s);
  return l;
}

TEST_F(Reliability, InterruptFinishesTheStepAndWritesASummary) {
  const std::string scene = write("ok.json", kTinyScene);
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string o = out(sig == SIGINT ? "int" : "term");
    const pid_t pid =
        spawn({"run", scene, "--steps", "1000000", "--frames-every", "4", "--out", o}, out("log.txt"));
    // Wait until a few steps are on disk (each line is flushed as its step ends).
    const auto t0 = std::chrono::steady_clock::now();
    while (lines(o + "/stats.jsonl").size() < 4 &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    std::ifstream logFile(out("log.txt"));
    const std::string log((std::istreambuf_iterator<char>(logFile)), std::istreambuf_iterator<char>());
    ASSERT_TRUE(WIFEXITED(status)) << log;
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig) << log;
    EXPECT_TRUE(contains(log, sig == SIGINT ? "interrupted by SIGINT" : "interrupted by SIGTERM")) << log;
    const auto summary = nlohmann::json::parse(std::ifstream(o + "/summary.json"));
    EXPECT_EQ(summary["status"], "interrupted");
    EXPECT_TRUE(summary["interrupted"].get<bool>());
    // Every completed step is in stats.jsonl, each line whole, step 0 through summary.steps.
    const auto stats = lines(o + "/stats.jsonl");
    ASSERT_EQ(stats.size(), summary["steps"].get<std::size_t>() + 1) << log;
    for (std::size_t i = 0; i < stats.size(); ++i) EXPECT_EQ(nlohmann::json::parse(stats[i])["step"], i);
    EXPECT_GE(stats.size(), 4u);
  }
}

TEST_F(Reliability, CliRejectsBadNumbers) {
  const std::string scene = write("ok.json", kTinyScene);
  for (const char* bad :
       {"--steps ''", "--steps ' 3'", "--steps +3", "--steps 3x", "--seed 9223372036854775808", "--seed -1",
        "--threads 0x10", "--set vorticity.stretching=4294967297", "--set vorticity.stretching=2"}) {
    const Result r = eddy("run " + scene + " --frames-every 0 --quiet --out " + out() + " " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
  }
  const Result r =
      eddy("run " + scene + " --steps 1 --frames-every 0 --quiet --seed 9223372036854775807 --out " + out());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(out() + "/summary.json"))["seed"].get<std::int64_t>(),
            INT64_MAX);
  EXPECT_EQ(eddy("sdf --density x.npy --threshold nan --out y.npy").code, 2);
  EXPECT_EQ(eddy("sdf --density x.npy --threshold '' --out y.npy").code, 2);
}

TEST_F(Reliability, TotalParticleBudgetsAcrossEmittersAndOperations) {
  // 5000 emitters of 2000 vortons each: each one within its own cap, 10 M together.
  nlohmann::json scene = {{"version", 1}, {"emitters", nlohmann::json::array()}};
  for (int i = 0; i < 5000; ++i) {
    scene["emitters"].push_back({{"type", "vortex_ring"},
                                 {"center", {0, 0, 0}},
                                 {"ring_radius", 0.5},
                                 {"core_radius", 0.1},
                                 {"circulation", 1},
                                 {"vortons", 2000}});
  }
  Result r = eddy("run " + write("many.json", scene.dump()) + " --steps 1 --frames-every 0 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "many.json") && contains(r.output, "budget of 2000000 vortons") &&
              contains(r.output, "--max-vortons"))
      << r.output;
  // Two operations of 3 M tracers each.
  scene = {{"version", 1},
           {"operations", {{{"type", "emit"}, {"count", 3000000}}, {{"type", "emit"}, {"count", 3000000}}}}};
  r = eddy("run " + write("tracers.json", scene.dump()) + " --steps 1 --frames-every 0 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "operations[1].count") && contains(r.output, "budget of 4000000 tracers"))
      << r.output;
  // A rate of 1e8 per second at dt = 0.05: 5 M in the first step.
  scene = {{"version", 1},
           {"parameters", {{"time.dt", 0.05}}},
           {"operations", {{{"type", "emit"}, {"rate", 1e8}}}}};
  r = eddy("run " + write("rate.json", scene.dump()) + " --steps 3 --frames-every 0 --out " + out());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "rate.json: step 1") && contains(r.output, "operations[0].rate"))
      << r.output;
}

// The person running the CLI may lower or raise the budgets; the message names the limit in force.
TEST_F(Reliability, BudgetsAreSetFromTheCommandLine) {
  nlohmann::json scene = {{"version", 1}, {"emitters", nlohmann::json::array()}};
  for (int i = 0; i < 3; ++i) {
    scene["emitters"].push_back({{"type", "vortex_ring"},
                                 {"center", {0, 2 * i, 0}},
                                 {"ring_radius", 0.5},
                                 {"core_radius", 0.1},
                                 {"circulation", 1},
                                 {"vortons", 400}});
  }
  const std::string file = write("three.json", scene.dump());
  const std::string run = "run " + file + " --steps 1 --frames-every 0 --quiet --out " + out();
  Result r = eddy(run + " --max-vortons 1000");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "emitters[2]") && contains(r.output, "budget of 1000 vortons") &&
              contains(r.output, "--max-vortons"))
      << r.output;
  r = eddy(run + " --max-vortons 1300");
  EXPECT_EQ(r.code, 0) << r.output;
  const nlohmann::json tracers = {{"version", 1}, {"operations", {{{"type", "emit"}, {"count", 3000}}}}};
  const std::string emit =
      "run " + write("tracers.json", tracers.dump()) + " --steps 1 --frames-every 0 --quiet --out " + out();
  r = eddy(emit + " --max-tracers 2000");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "budget of 2000 tracers") && contains(r.output, "--max-tracers"))
      << r.output;
  r = eddy(emit + " --max-tracers 3000");
  EXPECT_EQ(r.code, 0) << r.output;
  r = eddy(run + " --max-vortons 0");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--max-vortons")) << r.output;
}

TEST_F(Reliability, MessagesQuoteAtMostAnExcerpt) {
  const nlohmann::json scene = {{"version", 1},
                                {"parameters", {{"surface.strategy", std::string(10'000'000, 'x')}}}};
  const Result r = eddy("run " + write("long.json", scene.dump()) + " --frames-every 0");
  EXPECT_EQ(r.code, 2) << r.output.substr(0, 300);
  EXPECT_LT(r.output.size(), 600u) << r.output.substr(0, 300);
  EXPECT_TRUE(contains(r.output, "surface.strategy")) << r.output.substr(0, 300);
}

}  // namespace
