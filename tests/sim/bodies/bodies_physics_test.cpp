// Bodies in running scenes: a released sphere's acceleration against the added-mass law, no particle ever
// inside a body (fixed in a stream, and moving), a kinematic body capping dt, a hot sphere starting a plume,
// the shipped body scenes doing what they show. Each prints what it measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "engine/scene.h"
#include "sim/world.h"

namespace eddy {
namespace {

nlohmann::json sceneJson(const std::string& name) {
  std::ifstream in(std::string(EDDY_ASSET_DIR) + "/scenes/" + name + ".json");
  return nlohmann::json::parse(in);
}

SceneFile fromJson(const nlohmann::json& j, const std::string& name) {
  return parseScene(j.dump(), name + ".json");
}

// The deepest any of `points` lies inside any body (m; 0 when none is inside).
float deepestInside(const World& w, std::span<const glm::vec3> points) {
  float deepest = 0.0f;
  for (const Body& b : w.bodies().bodies())
    for (const glm::vec3& x : points) deepest = std::min(deepest, b.distance(x));
  return deepest;
}

// A sphere released from rest in still fluid: (rho_s + rho_f / 2) dV/dt = (rho_s - rho_f) g, the added
// mass (rho_f V / 2) taken from its fitted no-through sources.
TEST(Bodies, ReleasedSphereAcceleratesAtTheAddedMassRate) {
  for (double ratio : {2.0, 0.5}) {
    const std::string text =
        R"({"version": 1, "name": "release", "parameters": {"fluid.gravity": [0, -9.81, 0],
        "fluid.ambient_density": 1000, "time.dt": 0.005, "walls.panel_spacing": 0.02, "bodies.drag": "none"},
        "bodies": [{"type": "sphere", "radius": 0.1, "motion": "dynamic", "density": )" +
        std::to_string(1000.0 * ratio) + R"(}], "emitters": []})";
    World w;
    w.load(parseScene(text, "release.json"));
    for (int n = 0; n < 20; ++n) w.step();
    const Body& b = w.bodies().bodies()[0];
    const double a = double(b.velocity.y) / w.stats().time;
    const double exact = (ratio - 1.0) * -9.81 / (ratio + 0.5);
    std::printf(
        "released sphere, rho_s/rho_f = %.1f: a = %.4f m/s^2, (rho_s - rho_f) g / (rho_s + rho_f/2) = "
        "%.4f (error %.2f%%)\n",
        ratio, a, exact, 100.0 * std::abs(a / exact - 1.0));
    EXPECT_NEAR(a / exact, 1.0, 0.05);
  }
}

// A fixed sphere in a stream with 10^5 tracers (and the scene's ring of vortons) for 500 steps: none ever
// inside it.
TEST(Bodies, NoParticleEntersAFixedSphereInAStream) {
  nlohmann::json j = sceneJson("sphere-in-stream");
  // The whole stream filled, and fed upstream at the rate the wind carries tracers out (1.8 m at 0.5 m/s).
  for (auto& op : j["operations"])
    if (op["type"] == "emit" && op.contains("count")) {
      op["count"] = 100000;
      op["size"] = {1.8, 0.8, 0.8};
    } else if (op["type"] == "emit") {
      op["rate"] = 30000;
      op["size"] = {0.1, 0.8, 0.8};
    }
  j["parameters"]["tracers.grid_spacing"] = 0.05;  // the tracers' velocity grid: the test's cost
  World w;
  w.load(fromJson(j, "sphere-in-stream"));
  ASSERT_GE(w.tracers().size(), 100000u);
  float tracers = 0.0f, vortons = 0.0f;
  std::size_t fewest = w.tracers().size();
  for (int n = 0; n < 500; ++n) {
    w.step();
    tracers = std::min(tracers, deepestInside(w, w.tracers().position));
    vortons = std::min(vortons, deepestInside(w, w.vortons().position));
    fewest = std::min(fewest, w.tracers().size());
  }
  std::printf(
      "sphere in a stream, 500 steps (t = %.2f s), at least %zu tracers: deepest tracer inside %.2e m, "
      "deepest vorton %.2e m\n",
      w.stats().time, fewest, -tracers, -vortons);
  EXPECT_GE(fewest, 90000u);
  EXPECT_GE(tracers, 0.0f);
  EXPECT_GE(vortons, 0.0f);
}

// A kinematic sphere driven through tracers and vortons: none ends inside it, and a body faster than the
// CFL limit caps dt instead of tunnelling.
TEST(Bodies, MovingSphereSweepsParticlesAsideAndCapsTheTimeStep) {
  for (double speed : {0.5, 40.0}) {
    const std::string text = R"({"version": 1, "name": "moving", "parameters": {"fluid.gravity": [0, 0, 0],
        "vorticity.baroclinic": 0, "time.dt": 0.01, "time.cfl": 0.5, "velocity.solver": "treecode",
        "walls.panel_spacing": 0.03, "tracers.grid_spacing": 0.03},
        "bodies": [{"type": "sphere", "position": [-0.6, 0, 0], "radius": 0.15, "motion": "kinematic",
                    "velocity": [)" +
                             std::to_string(speed) +
                             R"(, 0, 0]}],
        "emitters": [{"type": "density_ball", "center": [0.3, 0, 0], "radius": 0.2, "density_excess": 1,
                      "spacing": 0.04}],
        "operations": [{"type": "emit", "target": "tracers", "shape": "box", "center": [0, 0, 0],
                        "size": [1.6, 0.5, 0.5], "count": 20000}]})";
    World w;
    w.load(parseScene(text, "moving.json"));
    float minRadius = 1e9f;
    for (float r : w.vortons().radius) minRadius = std::min(minRadius, r);
    float tracers = 0.0f, vortons = 0.0f;
    double largestDt = 0.0;
    int steps = 0;
    while (w.bodies().bodies()[0].position.x < 0.6f && steps < 400) {
      w.step();
      ++steps;
      tracers = std::min(tracers, deepestInside(w, w.tracers().position));
      vortons = std::min(vortons, deepestInside(w, w.vortons().position));
      largestDt = std::max(largestDt, w.stats().dt);
    }
    const double cap = 0.5 * minRadius / speed;
    std::printf(
        "kinematic sphere at %.1f m/s through the fluid, %d steps: largest dt %.2e s (cap %.2e s), deepest "
        "tracer inside %.2e m, deepest vorton %.2e m\n",
        speed, steps, largestDt, std::min(0.01, cap), -tracers, -vortons);
    EXPECT_GE(w.bodies().bodies()[0].position.x, 0.6f);
    EXPECT_LE(largestDt, std::min(0.01, cap) * 1.0001);
    EXPECT_GE(tracers, 0.0f);
    EXPECT_GE(vortons, 0.0f);
  }
}

TEST(BodyScenes, FloatingBallRisesAndHeavyBallSettlesOnTheGround) {
  World w;
  w.load(loadSceneFile(std::string(EDDY_ASSET_DIR) + "/scenes/floating-ball.json"));
  const float lightY0 = w.bodies().bodies()[0].position.y;
  for (int n = 0; n < 150; ++n) w.step();
  const Body& light = w.bodies().bodies()[0];
  const Body& heavy = w.bodies().bodies()[1];
  const float rest = -0.5f + heavy.geometry.size.x;  // on the ground
  std::printf(
      "floating-ball after %.2f s: light ball %.3f -> %.3f m (rising at %.2f m/s); heavy ball at %.4f m "
      "(resting height %.4f), speed %.3f m/s\n",
      w.stats().time, lightY0, light.position.y, light.velocity.y, heavy.position.y, rest,
      glm::length(heavy.velocity));
  EXPECT_GT(light.position.y, lightY0 + 0.5f);
  EXPECT_NEAR(heavy.position.y, rest, 1e-4f);  // contact lifts the sphere's lowest point onto the ground
  EXPECT_LT(glm::length(heavy.velocity), 0.1f);
  // The tilted block (half extents 0.1, 0.05, 0.07) sinks, lands on a corner and turns onto its largest face:
  // its shortest axis vertical, its centre one half extent above the ground.
  const Body& block = w.bodies().bodies()[2];
  const float tilt = std::acos(std::min(1.0f, std::abs(glm::mat3_cast(block.orientation)[1].y))) * 57.2958f;
  std::printf("floating-ball's block: height %.4f m (resting -0.4500), tilt %.3f deg, speed %.3f m/s\n",
              block.position.y, tilt, glm::length(block.velocity));
  EXPECT_NEAR(block.position.y, -0.45f, 1e-3f);
  EXPECT_LT(tilt, 1.0f);
  EXPECT_LT(glm::length(block.velocity), 0.05f);
}

// Water dropped into the bowl (liquid.model = flip): most of it pools in the cavity, what splashes over the
// rim lands on the ground (nothing floats beside the shell), no particle ever enters the shell, and the
// pool's surface comes to rest near the level its volume fills the bowl to.
TEST(BodyScenes, PouredWaterPoolsInTheBowl) {
  World w;
  w.load(loadSceneFile(std::string(EDDY_ASSET_DIR) + "/scenes/pour-into-bowl.json"));
  const Body& bowl = w.bodies().bodies()[0];
  const float inner = bowl.geometry.size.x;
  const float ground = -0.45f;
  float deepest = 0.0f;
  // It lands at about 0.35 s and sloshes; by 2.5 s it has settled.
  while (w.stats().time < 2.5) {
    w.step();
    deepest = std::min(deepest, deepestInside(w, w.vortons().position));
  }
  double mass = 0.0, pooled = 0.0, height = 0.0;
  std::size_t spilled = 0, floating = 0;
  const Vortons& v = w.vortons();
  for (std::size_t i = 0; i < v.size(); ++i) {
    const glm::vec3 p = bowl.toLocal(v.position[i]);
    const double q = v.densityExcess[i] * v.volume[i];
    mass += q;
    if (p.y < 0.0f && glm::length(p) < inner) {
      pooled += q;
      height += q * p.y;
    }
    if (p.y < 0.0f && glm::length(p) > inner + bowl.geometry.thickness) {
      ++spilled;
      floating += v.position[i].y > ground + 0.1f;
    }
  }
  std::printf(
      "pour-into-bowl after %.2f s: %.1f%% of the water in the bowl below its rim, the pool's mass height "
      "%.3f m "
      "(rim at 0, floor at %.2f); %zu particles spilled over the rim, %zu of them above the ground; deepest "
      "particle inside the shell %.2e m\n",
      w.stats().time, 100.0 * pooled / mass, height / pooled, -inner, spilled, floating, -deepest);
  EXPECT_GT(pooled / mass, 0.75);
  EXPECT_LT(height / pooled, -0.25);
  EXPECT_LE(floating, spilled / 20);
  EXPECT_GE(deepest, 0.0f);
}

// A ring fired through the hole of a triangle-mesh torus: it passes through, and no particle ever enters the
// mesh's solid.
TEST(BodyScenes, RingPassesThroughTheMeshTorus) {
  World w;
  w.load(loadSceneFile(std::string(EDDY_ASSET_DIR) + "/scenes/ring-through-torus.json"));
  const float torusY = w.bodies().bodies()[0].position.y;
  float deepest = 0.0f;
  for (int n = 0; n < 260; ++n) {
    w.step();
    deepest = std::min(deepest, deepestInside(w, w.vortons().position));
    deepest = std::min(deepest, deepestInside(w, w.tracers().position));
  }
  const float y = w.stats().diagnostics.centroid.y;
  std::printf(
      "ring through the torus after %.2f s: vorticity centroid at y = %.3f m (torus at %.2f m), deepest "
      "particle inside the mesh %.2e m\n",
      w.stats().time, y, torusY, -deepest);
  EXPECT_GT(y, torusY + 0.15f);  // through the hole and on (it travels about 0.3 m/s)
  EXPECT_GE(deepest, 0.0f);
}

// A sphere held 100 K above still air heats the fluid around it, exactly by what its wall reports, and the
// warmed fluid rises above it: a plume starts.
TEST(BodyHeat, HotSphereInStillAirSeedsItsFluidAndStartsAPlume) {
  World w;
  w.load(parseScene(R"({"version": 1, "name": "hot", "parameters": {"fluid.ambient_density": 1.2,
      "thermo.equation_of_state": "ideal_gas", "fluid.heat_diffusivity": 5e-4, "time.dt": 0.02,
      "remesh.spacing": 0.04, "velocity.solver": "treecode", "velocity.theta": 0.8},
    "emitters": [],
    "bodies": [{"type": "sphere", "radius": 0.2, "position": [0, 0, 0], "temperature": 393.15}]})",
                    "hot.json"));
  double reported = 0.0, rise = 0.0;
  for (int n = 1; n <= 200; ++n) {
    w.step();
    reported += w.stats().thermo.bodyHeat;
  }
  const Vortons& v = w.vortons();
  double content = 0.0, moment = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    content += v.temperature[i] * v.volume[i];
    moment += v.temperature[i] * v.volume[i] * v.position[i].y;
  }
  rise = moment / content;
  const double heat = w.stats().thermo.totals.heat;
  std::printf(
      "[ measured ] hot sphere after %.1f s: %zu vortons, heat %.6g J (reported through the wall "
      "%.6g J), heat centroid %.3f m above the sphere's centre, max T' %.1f K\n",
      w.stats().time, v.size(), heat, reported, rise, w.stats().thermo.totals.maxTemperature);
  EXPECT_GT(v.size(), 500u);
  EXPECT_GT(heat, 0.0);
  EXPECT_NEAR(heat / reported, 1.0, 1e-9);
  EXPECT_GT(rise, 0.2);  // above the sphere's equator by more than its radius
  EXPECT_LE(w.stats().thermo.totals.maxTemperature, 100.0 + 1e-6);
}

}  // namespace
}  // namespace eddy
