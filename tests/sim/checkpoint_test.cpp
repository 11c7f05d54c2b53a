// Checkpoints of the World: a World restored from a state written at step n steps on bitwise as the one
// that wrote it (every particle field, the clock, the stats line but its timings); the archive's checks
// catch a changed byte, a truncation and another format version.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/archive.h"
#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/scene.h"
#include "sim/world.h"

namespace eddy {
namespace {

// A small scene that exercises every piece of carried state: random emission with spread (the operations'
// streams and carries), tracers on a velocity grid, kills, remeshing, buoyancy (the health budget's work).
SceneFile busyScene(const std::string& solver) {
  return parseScene(R"({"version": 1, "name": "busy",
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.03, "velocity.solver": ")" +
                        solver +
                        R"(", "remesh.period": 5, "tracers.velocity": "grid", "fluid.viscosity": 1e-4},
    "emitters": [{"type": "density_ball", "center": [0, 0.3, 0], "radius": 0.12, "density_excess": 200,
                  "spacing": 0.03}],
    "operations": [
      {"type": "emit", "target": "vortons", "shape": "sphere", "center": [0.2, 0.2, 0], "radius": 0.05,
       "rate": 700, "template": {"vorticity": [0, 0, 2], "density_excess": 50, "core_radius": 0.03},
       "spread": {"vorticity": [1, 1, 1], "density_excess": 20}},
      {"type": "emit", "target": "tracers", "shape": "box", "center": [0, 0.2, 0], "size": [0.4, 0.2, 0.4],
       "rate": 3000, "count": 200},
      {"type": "kill_age", "target": "tracers", "max_age": 0.12},
      {"type": "kill_outside", "target": "vortons", "min": [-1, -0.3, -1], "max": [1, 1, 1],
       "fade_width": 0.2, "fade_rate": 4}]})",
                    "busy.json");
}

nlohmann::json withoutTimings(nlohmann::json j) {
  j.erase("stage_ms");
  j.erase("sdf_ms");
  return j;
}

struct Trajectory {
  std::vector<nlohmann::json> stats;
  Vortons vortons;
  Tracers tracers;
};

Trajectory continueFor(World& w, int steps) {
  Trajectory r;
  for (int n = 0; n < steps; ++n) {
    w.step();
    r.stats.push_back(withoutTimings(w.statsJson()));
  }
  r.vortons = w.vortons();
  r.tracers = w.tracers();
  return r;
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expectSame(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.stats.size(), b.stats.size());
  for (std::size_t i = 0; i < a.stats.size(); ++i)
    EXPECT_EQ(a.stats[i].dump(), b.stats[i].dump()) << "line " << i;
  EXPECT_TRUE(sameBits(a.vortons.position, b.vortons.position));
  EXPECT_TRUE(sameBits(a.vortons.vorticity, b.vortons.vorticity));
  EXPECT_TRUE(sameBits(a.vortons.densityExcess, b.vortons.densityExcess));
  EXPECT_TRUE(sameBits(a.vortons.age, b.vortons.age));
  EXPECT_TRUE(sameBits(a.tracers.position, b.tracers.position));
  EXPECT_TRUE(sameBits(a.tracers.density, b.tracers.density));
}

class CheckpointResume : public ::testing::TestWithParam<const char*> {};

TEST_P(CheckpointResume, RestoredWorldStepsOnBitwiseAsTheOneThatWroteIt) {
  const SceneFile scene = busyScene(GetParam());
  const std::vector<std::string> overrides = {"time.cfl=0.4"};
  World a;
  a.load(scene, 7, overrides);
  for (int n = 0; n < 12; ++n) a.step();  // past two remeshes and a kill of the first tracers
  ArchiveWriter out;
  a.writeState(out);
  const Trajectory straight = continueFor(a, 15);

  World b;
  b.load(scene, 7, overrides);
  ArchiveReader in(out.bytes(), "state.ckpt");
  b.readState(in);
  EXPECT_EQ(b.stats().step, 12);
  const Trajectory resumed = continueFor(b, 15);
  expectSame(straight, resumed);
  std::printf("%s: %zu vortons, %zu tracers at step 27; state %zu bytes\n", GetParam(),
              straight.vortons.size(), straight.tracers.size(), out.bytes().size());
  EXPECT_GT(straight.tracers.size(), 0u);
}
INSTANTIATE_TEST_SUITE_P(Solvers, CheckpointResume, ::testing::Values("treecode", "poisson", "direct"));

// Moving bodies are state too: a dynamic ball, a spinning kinematic box and a plane, resumed bitwise.
TEST(Checkpoint, MovingBodiesResumeBitwise) {
  const SceneFile scene = parseScene(R"({"version": 1, "name": "bodies",
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.03, "walls.panel_spacing": 0.04},
    "bodies": [{"type": "plane", "point": [0, -0.4, 0], "normal": [0, 1, 0]},
               {"type": "sphere", "radius": 0.1, "position": [0.3, 0, 0], "motion": "dynamic", "density": 2500},
               {"type": "box", "half_extents": [0.1, 0.05, 0.1], "position": [-0.3, 0, 0], "motion": "kinematic",
                "velocity": [0, 0.2, 0], "angular_velocity": [0, 3, 0]}],
    "emitters": [{"type": "density_ball", "center": [0, 0.3, 0], "radius": 0.12, "density_excess": 200,
                  "spacing": 0.03}]})",
                                     "bodies.json");
  World a;
  a.load(scene);
  for (int n = 0; n < 10; ++n) a.step();
  ArchiveWriter out;
  a.writeState(out);
  const Trajectory straight = continueFor(a, 10);
  World b;
  b.load(scene);
  ArchiveReader in(out.bytes(), "state.ckpt");
  b.readState(in);
  const Trajectory resumed = continueFor(b, 10);
  expectSame(straight, resumed);
  EXPECT_GT(std::abs(double(a.bodies().bodies()[0].velocity.y)), 0.1);  // it fell
}

TEST(Checkpoint, ResumesWithAnotherThreadCount) {
  const SceneFile scene = busyScene("treecode");
  World a;
  a.load(scene);
  for (int n = 0; n < 6; ++n) a.step();
  ArchiveWriter out;
  a.writeState(out);
  const Trajectory straight = continueFor(a, 8);
  parallel::setThreadCount(1);
  World b;
  b.load(scene);
  ArchiveReader in(out.bytes(), "state.ckpt");
  b.readState(in);
  const Trajectory resumed = continueFor(b, 8);
  parallel::setThreadCount(0);
  expectSame(straight, resumed);
}

TEST(Checkpoint, StateOfAnotherSceneIsRefused) {
  World a;
  a.load(busyScene("treecode"));
  ArchiveWriter out;
  a.writeState(out);
  World b;
  b.load(
      parseScene(R"({"version": 1, "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.1,
                     "density_excess": 10, "spacing": 0.05}]})",
                 "other.json"));
  ArchiveReader in(out.bytes(), "state.ckpt");
  try {
    b.readState(in);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("state.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("operations"), std::string::npos) << e.what();
  }
}

const ArchiveKind kKind{{'E', 'D', 'D', 'Y', 'T', 'E', 'S', 'T'}, 3, "test archive"};

std::string writeTemp(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = std::string(EDDY_BINARY_DIR) + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return path;
}

std::string errorOf(const std::string& path) {
  try {
    readArchiveFile(path, kKind);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Archive, EverySingleByteCorruptionIsDetected) {
  ArchiveWriter w;
  w.beginSection("numbers");
  w.f64(3.25);
  w.array(std::vector<float>{1, 2, 3});
  w.text("tail");
  const std::vector<std::uint8_t> file = archiveFileBytes(kKind, w.bytes());
  const std::string good = writeTemp("archive_good.bin", file);
  const std::vector<std::uint8_t> payload = readArchiveFile(good, kKind);
  ArchiveReader r(payload, good);
  r.expectSection("numbers");
  EXPECT_EQ(r.f64(), 3.25);
  EXPECT_EQ(r.array<float>(), (std::vector<float>{1, 2, 3}));
  EXPECT_EQ(r.text(), "tail");
  r.expectEnd();
  // Flip each byte in turn (header and payload): every one is refused, none crashes.
  for (std::size_t i = 0; i < file.size(); ++i) {
    std::vector<std::uint8_t> bad = file;
    bad[i] ^= 0x5a;
    const std::string path = writeTemp("archive_bad.bin", bad);
    EXPECT_FALSE(errorOf(path).empty()) << "byte " << i;
  }
  std::vector<std::uint8_t> flipped = file;
  flipped.back() ^= 1;
  EXPECT_NE(errorOf(writeTemp("archive_bad.bin", flipped)).find("corrupt"), std::string::npos);
  std::vector<std::uint8_t> cut(file.begin(), file.end() - 3);
  EXPECT_NE(errorOf(writeTemp("archive_cut.bin", cut)).find("truncated"), std::string::npos);
  std::vector<std::uint8_t> other = file;
  other[8] = 9;  // format version 9
  const std::string message = errorOf(writeTemp("archive_version.bin", other));
  EXPECT_NE(message.find("format 9"), std::string::npos) << message;
  EXPECT_NE(message.find("format 3"), std::string::npos) << message;
  EXPECT_NE(errorOf(std::string(EDDY_BINARY_DIR) + "/no-such-archive.bin").find("cannot open"),
            std::string::npos);
}

TEST(Archive, ReaderRefusesLengthsPastTheEnd) {
  ArchiveWriter w;
  w.beginSection("a");
  w.u64(1ull << 60);  // read back as an array's count
  ArchiveReader r(w.bytes(), "x.bin");
  r.expectSection("a");
  EXPECT_THROW(r.array<float>(), InputError);
  ArchiveReader wrong(w.bytes(), "x.bin");
  EXPECT_THROW(wrong.expectSection("b"), InputError);
}

}  // namespace
}  // namespace eddy
