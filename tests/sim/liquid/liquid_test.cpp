// The free-surface liquid (liquid.model = flip): hydrostatic rest, a checkpoint resumed bitwise, its pipeline
// and the input errors its scene fields give. The long runs are in liquid_physics_test.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/archive.h"
#include "engine/error.h"
#include "engine/scene.h"
#include "sim/world.h"
#include "tests/sim/liquid/liquid_scenes.h"

namespace eddy {
namespace {

using namespace liquid_test;

// Still water: after 2 s the water is still (max speed <= 1e-3 sqrt(g H)) and its surface flat (its height
// varies by <= 0.1 h over the tank).
TEST(Liquid, StillWaterStaysStillAndFlat) {
  const double h = 0.025, depth = 0.2;
  World w;
  w.load(parse(boxScene("[0.4, 0.3, 0.2]", "[0.4, 0.2, 0.2]", h, R"(, "time.dt": 0.01)")));
  while (w.stats().time < 2.0 - 1e-9) w.step();
  const float speed = maxSpeed(w);
  const std::vector<float> heights = surfaceHeights(w.sdf());
  ASSERT_FALSE(heights.empty());
  const auto [lo, hi] = std::minmax_element(heights.begin(), heights.end());
  const double bound = 1e-3 * std::sqrt(9.81 * depth);
  std::printf(
      "still water after %.2f s: max speed %.3e m/s (bound %.3e), surface %.5f..%.5f m (depth %.3f, "
      "variation %.2e h)\n",
      w.stats().time, speed, bound, *lo, *hi, depth, (*hi - *lo) / h);
  EXPECT_LE(speed, bound);
  EXPECT_LE(*hi - *lo, 0.1 * h);
  EXPECT_NEAR(0.5 * (*lo + *hi), depth, 0.1 * h);
}

// Still water around a submerged sphere resting on the floor: hydrostatic rest next to a curved, cut-cell
// wall, held to the open tank's bound (max speed <= 1e-3 sqrt(g H)), its kinetic energy to 1e-10 of the
// water's potential energy scale m g H, and its volume.
TEST(Liquid, StillWaterAroundASubmergedSphere) {
  World w;
  w.load(parse(
      R"({"version": 1, "name": "sphere", "parameters": {"liquid.model": "flip", "liquid.spacing": 0.025,
    "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.3, 0.3], "fluid.ambient_density": 1.2,
    "time.dt": 0.01, "time.cfl": 1.0},
    "bodies": [{"type": "sphere", "name": "rock", "position": [0.2, 0.08, 0.15], "radius": 0.07}],
    "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": [0.4, 0.2, 0.3]}]})"));
  const double v0 = w.stats().liquidVolume, depth = 0.2;
  // The water's volume is the tank's below its surface less the sphere's: the surface stage's wall
  // normalization keeps the splat from dipping along the sphere and the floor.
  const double exact = 0.4 * 0.2 * 0.3 - 4.0 / 3.0 * 3.14159265358979 * 0.07 * 0.07 * 0.07;
  std::printf("water around a sphere at rest: volume inside the surface %.6f m^3, exact %.6f (%+.3f%%)\n", v0,
              exact, 100.0 * (v0 / exact - 1.0));
  EXPECT_NEAR(v0 / exact, 1.0, 0.005);
  double mass = 0.0;
  for (float v : w.vortons().volume) mass += 1000.0 * v;
  while (w.stats().time < 2.0 - 1e-9) w.step();
  const double speed = maxSpeed(w), scale = std::sqrt(9.81 * depth);
  const double energy = w.statsJson()["kinetic_energy"].get<double>();
  std::printf(
      "water around a sphere after %.2f s: max speed %.2e m/s = %.2e sqrt(g H), kinetic energy %.2e J = "
      "%.2e m g H, volume %+.3f%%\n",
      w.stats().time, speed, speed / scale, energy, energy / (mass * 9.81 * depth),
      100 * (w.stats().liquidVolume / v0 - 1));
  EXPECT_LE(speed, 1e-3 * scale);
  EXPECT_LE(energy, 1e-10 * mass * 9.81 * depth);
  EXPECT_NEAR(w.stats().liquidVolume / v0, 1.0, 0.005);
}

// A ball of liquid spun as a rigid body in zero gravity without surface tension: the affine transfer (APIC)
// carries each particle's velocity gradient, so the round trip to the grid keeps the rotation (Jiang et al.
// 2015: angular momentum is conserved by the transfers); PIC's averaging takes it away.
TEST(Liquid, SpinningDropKeepsItsAngularMomentumWithTheAffineTransfer) {
  const std::string text = R"({"version": 1, "name": "spin", "parameters": {"liquid.model": "flip",
    "liquid.spacing": 0.002, "liquid.domain_min": [-0.02, -0.02, -0.02], "liquid.domain_max": [0.02, 0.02, 0.02],
    "fluid.gravity": [0, 0, 0], "fluid.ambient_density": 1.2, "time.dt": 0.002},
    "emitters": [{"type": "liquid_ball", "center": [0, 0, 0], "radius": 0.01}]})";
  auto spin = [&](const std::string& transfer) {
    World w;
    const std::string overrides[] = {transfer};
    w.load(parse(text), 1, overrides);
    Vortons v = w.vortons();
    std::vector<glm::vec3> u(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) u[i] = glm::cross(glm::vec3(0.0f, 0.0f, 10.0f), v.position[i]);
    w.setVortons(v, u);
    auto momentum = [&] {
      double l = 0.0;
      for (std::size_t i = 0; i < w.vortons().size(); ++i)
        l += double(w.vortons().volume[i]) * double(glm::cross(w.vortons().position[i], w.velocity()[i]).z);
      return l;
    };
    const double l0 = momentum();
    while (w.stats().time < 0.1 - 1e-9) w.step();
    return momentum() / l0;
  };
  const double apic = spin("liquid.transfer=apic"), pic = spin("liquid.flip_ratio=0");
  std::printf("spinning drop after 0.1 s: angular momentum %.4f of its start with APIC, %.4f with PIC\n",
              apic, pic);
  EXPECT_GT(apic, 0.95);
  EXPECT_LT(pic, 0.7);
}

void resumeBitwise(const std::string& transfer);

// `a` runs `steps` steps of the scene and writes its state; `b` loads the scene and reads that state.
void restoredTwin(const SceneFile& scene, std::span<const std::string> overrides, int steps, World& a,
                  World& b) {
  a.load(scene, 1, overrides);
  for (int n = 0; n < steps; ++n) a.step();
  ArchiveWriter out;
  a.writeState(out);
  b.load(scene, 1, overrides);
  ArchiveReader in(out.bytes(), "state.ckpt");
  b.readState(in);
}

// With either transfer (APIC's velocity gradients are state, written in the checkpoint's liquid section).
TEST(Liquid, CheckpointResumesBitwise) {
  for (const char* transfer : {"liquid.transfer=flip", "liquid.transfer=apic"}) {
    SCOPED_TRACE(transfer);
    resumeBitwise(transfer);
  }
}

void resumeBitwise(const std::string& transfer) {
  const SceneFile scene =
      parse(boxScene("[0.3, 0.2, 0.1]", "[0.1, 0.15, 0.1]", 0.02, R"(, "time.dt": 0.005)"));
  const std::string overrides[] = {transfer};
  World a, b;
  restoredTwin(scene, overrides, 10, a, b);
  for (int n = 0; n < 10; ++n) {
    a.step();
    b.step();
  }
  ASSERT_EQ(a.vortons().size(), b.vortons().size());
  EXPECT_EQ(a.statsJson()["kinetic_energy"], b.statsJson()["kinetic_energy"]);
  for (std::size_t i = 0; i < a.vortons().size(); ++i) {
    ASSERT_EQ(a.vortons().position[i], b.vortons().position[i]) << i;
    ASSERT_EQ(a.velocity()[i], b.velocity()[i]) << i;
  }
  EXPECT_GT(maxSpeed(a), 0.1f);
}

// A dynamic ball in the liquid resumes bitwise too: its state is the body's, and the solids are sampled
// again where the checkpoint puts it.
TEST(Liquid, CheckpointWithAFloatingBallResumesBitwise) {
  const SceneFile scene = parse(
      R"({"version": 1, "name": "x", "parameters": {"liquid.model": "flip", "fluid.ambient_density": 1.2,
    "liquid.spacing": 0.02, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.3, 0.2],
    "time.dt": 0.01, "walls.panel_spacing": 0.02},
    "bodies": [{"type": "sphere", "name": "ball", "position": [0.2, 0.2, 0.1], "radius": 0.05,
                "motion": "dynamic", "density": 500}],
    "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": [0.4, 0.12, 0.2]}]})");
  World a, b;
  restoredTwin(scene, {}, 10, a, b);
  for (int n = 0; n < 10; ++n) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.bodies().bodies()[0].position, b.bodies().bodies()[0].position);
  EXPECT_EQ(a.bodies().bodies()[0].velocity, b.bodies().bodies()[0].velocity);
  ASSERT_EQ(a.vortons().size(), b.vortons().size());
  for (std::size_t i = 0; i < a.vortons().size(); ++i)
    ASSERT_EQ(a.vortons().position[i], b.vortons().position[i]) << i;
  EXPECT_LT(a.bodies().bodies()[0].position.y, 0.2f);  // it fell into the water
}

TEST(Liquid, LiquidSceneHasItsOwnPipeline) {
  World w;
  w.load(parse(boxScene("[0.3, 0.2, 0.1]", "[0.1, 0.15, 0.1]", 0.02)));
  EXPECT_TRUE(w.isLiquid());
  EXPECT_EQ(w.pipeline(), (std::vector<std::string>{"liquid", "surface", "diagnostics", "health"}));
  w.step();
  const nlohmann::json j = w.statsJson();
  EXPECT_TRUE(j.contains("liquid"));
  for (const char* row : {"transfer", "pressure", "advect", "relax", "splat", "identify", "eikonal"})
    EXPECT_TRUE(j["stage_ms"].contains(row)) << row;
}

// Bad input: exit 2 (InputError) naming the file and field.
void expectInputError(const std::string& text, const std::string& field) {
  World w;
  try {
    w.load(parse(text, "bad.json"));
    ADD_FAILURE() << "no error for " << field;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.json"), std::string::npos) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
  }
}

TEST(Liquid, BadInputNamesTheFileAndField) {
  expectInputError(
      boxScene("[0.3, 0.2, 0.1]", "[0.1, 0.15, 0.1]", 0.02, R"(, "liquid.surface_tension": -0.1)"),
      "liquid.surface_tension");
  expectInputError(boxScene("[0.3, 0.2, 0.1]", "[0.1, 0.15, 0.1]", 0.02, R"(, "fluid.ambient_density": 100)"),
                   "fluid.ambient_density");
  expectInputError(boxScene("[0.3, 0.2, 0.1]", "[0.5, 0.15, 0.1]", 0.02), "emitters[0].max");
  expectInputError(boxScene("[0.3, 0.2, 0.1]", "[0.1, 0.15, 0.1]", 0.02, R"(, "liquid.spacing": 0.00001)"),
                   "liquid.spacing");
  // A liquid emitter without the liquid model, and a gas emitter in a liquid scene.
  expectInputError(R"({"version": 1, "name": "x", "emitters": [{"type": "liquid_box", "min": [0, 0, 0],
    "max": [0.1, 0.1, 0.1]}]})",
                   "emitters[0].type");
  expectInputError(
      R"({"version": 1, "name": "x", "parameters": {"liquid.model": "flip", "fluid.ambient_density": 1,
    "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.4, 0.4]}, "emitters": [{"type": "density_ball",
    "center": [0.2, 0.2, 0.2], "radius": 0.1, "density_excess": 100, "spacing": 0.05}]})",
      "emitters[0].type");
  // A region that lies wholly inside a solid.
  expectInputError(
      R"({"version": 1, "name": "x", "parameters": {"liquid.model": "flip", "fluid.ambient_density": 1,
    "liquid.spacing": 0.05, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.4, 0.4]},
    "bodies": [{"type": "box", "position": [0.2, 0.2, 0.2], "half_extents": [0.15, 0.15, 0.15]}],
    "emitters": [{"type": "liquid_ball", "center": [0.2, 0.2, 0.2], "radius": 0.1}]})",
      "emitters[0].radius");
}

// A kinematic body faster than the liquid's flow caps the step at time.cfl cells of its travel, and sweeps
// the particles aside without one ending inside it.
TEST(Liquid, FastKinematicBodyCapsTheStepAndLeavesNoParticleInside) {
  World w;
  w.load(parse(
      R"({"version": 1, "name": "x", "parameters": {"liquid.model": "flip", "fluid.ambient_density": 1.2,
    "liquid.spacing": 0.02, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.2, 0.2],
    "time.dt": 0.01, "time.cfl": 1.0, "walls.panel_spacing": 0.02},
    "bodies": [{"type": "sphere", "name": "ball", "position": [0.08, 0.08, 0.1], "radius": 0.04,
      "motion": "kinematic", "velocity": [5, 0, 0]}],
    "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": [0.4, 0.12, 0.2]}]})"));
  const double particleVolume = [&] {
    double v = 0.0;
    for (float x : w.vortons().volume) v += x;
    return v;
  }();
  int inside = 0;
  for (int n = 0; n < 10; ++n) {
    w.step();
    EXPECT_LE(w.stats().dt, 1.0 * 0.02 / 5.0 * (1.0 + 1e-6));
    const glm::vec3 c = w.bodies().bodies()[0].position;
    for (const glm::vec3& p : w.vortons().position)
      if (glm::length(p - c) < 0.04f) ++inside;
  }
  double v = 0.0;
  for (float x : w.vortons().volume) v += x;
  std::printf("fast ball: dt %.5f s, ball at x = %.3f m, %d particles inside, max speed %.2f m/s\n",
              w.stats().dt, w.bodies().bodies()[0].position.x, inside, maxSpeed(w));
  EXPECT_EQ(inside, 0);
  EXPECT_DOUBLE_EQ(v, particleVolume);
  EXPECT_GT(w.bodies().bodies()[0].position.x, 0.08f + 0.05f);
}

// A static body placed elsewhere between steps (the demo's drag) moves the liquid's solids with it: the
// particles it lands on are pushed out at the next step.
TEST(Liquid, PlacedBodyMovesTheLiquidsSolids) {
  World w;
  w.load(parse(
      R"({"version": 1, "name": "x", "parameters": {"liquid.model": "flip", "fluid.ambient_density": 1.2,
    "liquid.spacing": 0.02, "liquid.domain_min": [0, 0, 0], "liquid.domain_max": [0.4, 0.2, 0.2],
    "time.dt": 0.01, "walls.panel_spacing": 0.02},
    "bodies": [{"type": "sphere", "name": "ball", "position": [0.1, 0.08, 0.1], "radius": 0.04}],
    "emitters": [{"type": "liquid_box", "min": [0, 0, 0], "max": [0.4, 0.14, 0.2]}]})"));
  w.step();
  const glm::vec3 moved(0.26f, 0.08f, 0.1f);
  auto inside = [&] {
    int n = 0;
    for (const glm::vec3& p : w.vortons().position)
      if (glm::length(p - moved) < 0.035f) ++n;
    return n;
  };
  const int before = inside();
  w.placeBody(0, moved, glm::vec3(0.0f));
  w.step();
  std::printf("placed ball: %d particles inside its new place before the step, %d after\n", before, inside());
  EXPECT_GT(before, 100);
  EXPECT_EQ(inside(), 0);
}

}  // namespace
}  // namespace eddy
