// Conduction from heated surfaces against the closed form: a still half-space of fluid above a wall held
// DT above ambient from t = 0 gains the heat Q(t) = rho0 c_p DT A 2 sqrt(kappa t / pi) and takes the
// profile T' = DT erfc(y / (2 sqrt(kappa t))). The fluid is a lattice of vortons, diffused by PSE as the
// diffusion stage does (explicit Euler sub-steps) with the wall term after each step as the body-heat stage
// does. Also: the reported heat is exactly what the fluid gained, an adiabatic surface and one beyond the
// kernel's reach exchange nothing, a cold wall cools, and a bad temperature is rejected naming the field.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/archive.h"
#include "engine/error.h"
#include "engine/scene.h"
#include "sim/bodies/body_heat.h"
#include "sim/bodies/bodies.h"
#include "sim/dynamics/pse.h"
#include "sim/neighbors/cell_list.h"
#include "sim/world.h"

namespace eddy {
namespace {

constexpr float kH = 0.05f;
constexpr double kKappa = 0.01, kDT = 10.0;

// A slab of still vortons, 24 x 12 x 24 spacings, above the plane y = 0, first layer at h / 2.
Vortons slab() {
  Vortons v;
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 24; ++i)
        v.add(glm::vec3((i - 11.5f) * kH, (j + 0.5f) * kH, (k - 11.5f) * kH), glm::vec3(0.0f), kH,
              kH * kH * kH);
  return v;
}

constexpr double kRhoCp = 1000.0 * 1005.0, kAmbient = 293.15;

double heatContent(const Vortons& v) {
  double q = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) q += v.temperature[i] * v.volume[i];
  return q * kRhoCp;
}

// One diffusion step as the diffusion stage takes it: PSE rates plus the surfaces' image terms, explicit
// Euler. Returns the heat the wall gave (J).
double diffuse(Vortons& v, const std::optional<Plane>& wall, double dt, CellList& cells,
               SurfaceConduction& conduction, std::vector<double>& rate) {
  cells.build(v.position, CellList::cellSizeFor(pseCutoff(kH)));
  conduction.prepare(v, {}, wall, kAmbient, kH);
  pseRates(v.position, v.volume, std::span<const double>(v.temperature), cells, float(kKappa), kH, rate);
  const double q = conduction.empty() ? 0.0 : kRhoCp * dt * conduction.addRates(v, kKappa, rate);
  for (std::size_t i = 0; i < v.size(); ++i) v.temperature[i] += dt * rate[i];
  return q;
}

TEST(BodyHeat, HeatedWallConductsIntoAStillHalfSpaceAsTheClosedForm) {
  Vortons v = slab();
  std::optional<Plane> wall = Plane{};
  wall->temperature = kAmbient + kDT;
  const double dt = 0.02,
               tEnd = 4.0;  // PSE limit 0.125 h^2 / kappa = 0.031 s; sqrt(kappa t) = 4 h at the end
  CellList cells;
  SurfaceConduction conduction;
  std::vector<double> rate(v.size());
  double reported = 0.0;
  const int steps = int(std::lround(tEnd / dt));
  for (int n = 0; n < steps; ++n) reported += diffuse(v, wall, dt, cells, conduction, rate);
  const double area = 24.0 * 24.0 * kH * kH;
  const double exact = kRhoCp * kDT * area * 2.0 * std::sqrt(kKappa * tEnd / std::numbers::pi);
  const double q = heatContent(v);
  // The profile in the middle column against DT erfc(y / (2 sqrt(kappa t))).
  double err2 = 0.0;
  int layers = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::abs(v.position[i].x) > 0.5f * kH || std::abs(v.position[i].z) > 0.5f * kH) continue;
    const double y = v.position[i].y, t = kDT * std::erfc(y / (2.0 * std::sqrt(kKappa * tEnd)));
    err2 += (v.temperature[i] - t) * (v.temperature[i] - t);
    ++layers;
  }
  const double profile = std::sqrt(err2 / std::max(layers, 1)) / kDT;
  std::printf(
      "[ measured ] heat after %.1f s: %.5g J against 2 rho c_p DT A sqrt(kappa t / pi) = %.5g J "
      "(%+.2f%%); reported %.5g J; profile RMS error %.4f DT over %d nodes of the middle columns\n",
      tEnd, q, exact, 100.0 * (q / exact - 1.0), reported, profile, layers);
  EXPECT_NEAR(q / exact, 1.0, 0.03);
  EXPECT_NEAR(reported / q, 1.0, 1e-9);  // the interior PSE conserves heat: all of it came through the wall
  EXPECT_LT(profile, 0.02);
  EXPECT_GT(layers, 8);
}

TEST(BodyHeat, AdiabaticOrDistantSurfacesExchangeNothingAndAColdWallCools) {
  Vortons v = slab();
  std::optional<Plane> wall = Plane{};
  CellList cells;
  SurfaceConduction conduction;
  std::vector<double> rate(v.size());
  EXPECT_EQ(diffuse(v, wall, 0.02, cells, conduction, rate), 0.0);  // adiabatic: temperature 0
  EXPECT_TRUE(conduction.empty());
  wall->temperature = kAmbient + kDT;
  wall->point = glm::vec3(0.0f, -4.0f * kH, 0.0f);  // the nearest vorton 4.5 h away: beyond 3 eps
  EXPECT_EQ(diffuse(v, wall, 0.02, cells, conduction, rate), 0.0);
  // A wall colder than the fluid takes heat out, and the fluid stays between the two temperatures.
  wall->point = glm::vec3(0.0f);
  wall->temperature = kAmbient - 5.0;
  double q = 0.0;
  for (int n = 0; n < 50; ++n) q += diffuse(v, wall, 0.02, cells, conduction, rate);
  EXPECT_LT(q, 0.0);
  double lowest = 0.0, highest = -1e9;
  for (double t : v.temperature) lowest = std::min(lowest, t), highest = std::max(highest, t);
  EXPECT_GE(lowest, -5.0);
  EXPECT_LE(highest, 0.0);
  EXPECT_NEAR(q / heatContent(v), 1.0, 1e-9);
}

// Through the World: a ball of fluid resting on a heated ground (no gravity, no flow) takes the ground's
// heat, and the fluid's heat content grows by exactly the heat the steps report (remeshing included).
TEST(BodyHeat, HeatedGroundWarmsTheFluidOnItAndTheBudgetCloses) {
  World w;
  w.load(parseScene(R"({"version": 1, "name": "warm", "parameters": {"fluid.gravity": [0, 0, 0],
      "vorticity.baroclinic": 0, "fluid.heat_diffusivity": 0.002, "thermo.equation_of_state": "none",
      "time.dt": 0.02, "surface.max_distance": 0.1},
    "emitters": [{"type": "density_ball", "center": [0, 0.2, 0], "radius": 0.2, "density_excess": 1.0,
                  "spacing": 0.04}],
    "bodies": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "temperature": 313.15}]})",
                    "warm.json"));
  const double heat0 = w.stats().thermo.totals.heat;
  double reported = 0.0;
  for (int n = 0; n < 40; ++n) {
    w.step();
    EXPECT_GT(w.stats().thermo.bodyHeat, 0.0) << "step " << n + 1;
    reported += w.stats().thermo.bodyHeat;
  }
  const double gained = w.stats().thermo.totals.heat - heat0;
  std::printf(
      "[ measured ] heated ground: fluid heat +%.6g J, reported through the wall %.6g J, max T' %.3f K\n",
      gained, reported, w.stats().thermo.totals.maxTemperature);
  EXPECT_GT(gained, 0.0);
  EXPECT_NEAR(gained / reported, 1.0, 1e-6);
  EXPECT_LE(w.stats().thermo.totals.maxTemperature, 20.0);
}

// A hot sphere in still air that no vorton carries: the remesh seeds fluid beside it, the wall heats that,
// and the warm air rises (the ideal gas's buoyancy through the baroclinic term). The heat the fluid holds is
// exactly what the wall gave, and its centroid climbs above the sphere.
// A body with a heat capacity cools by what it gives the fluid: m c dT_body = -Q, Q the heat through its
// wall, which is also the fluid's gain; it gives less than the same sphere held at its first temperature.
TEST(BodyHeat, ABodyWithAHeatCapacityCoolsByTheHeatItGives) {
  auto run = [](bool capacity, double& reported, double& fluid) {
    World w;
    w.load(parseScene(
        std::string(R"({"version": 1, "name": "cooling", "parameters": {"fluid.ambient_density": 1.2,
        "thermo.equation_of_state": "ideal_gas", "fluid.heat_diffusivity": 5e-4, "time.dt": 0.02,
        "remesh.spacing": 0.04, "velocity.solver": "treecode", "velocity.theta": 0.8},
      "emitters": [],
      "bodies": [{"type": "sphere", "radius": 0.2, "position": [0, 0, 0], "temperature": 393.15)") +
            (capacity ? R"(, "heat_capacity": 500, "density": 5)" : "") + "}]}",
        "cooling.json"));
    reported = 0.0;
    for (int n = 1; n <= 60; ++n) {
      w.step();
      reported += w.stats().thermo.bodyHeat;
    }
    fluid = w.stats().thermo.totals.heat;
    return w.bodies().bodies()[0];
  };
  double heldHeat = 0.0, heldFluid = 0.0, heat = 0.0, fluid = 0.0;
  const Body held = run(false, heldHeat, heldFluid);
  const Body cooled = run(true, heat, fluid);
  const double capacity = cooled.mass() * cooled.heatCapacity;  // J/K
  const double lost = (393.15 - cooled.temperature) * capacity;
  std::printf(
      "[ measured ] cooling sphere (m c = %.4g J/K) after 1.2 s: %.4f K, lost %.6g J, gave through the "
      "wall %.6g J, fluid's heat %.6g J; the thermostat gave %.6g J\n",
      capacity, cooled.temperature, lost, heat, fluid, heldHeat);
  EXPECT_EQ(held.temperature, 393.15);
  EXPECT_LT(cooled.temperature, 393.15 - 0.5);
  EXPECT_NEAR(lost / heat, 1.0, 1e-9);
  EXPECT_NEAR(fluid / heat, 1.0, 1e-9);
  EXPECT_LT(heat, heldHeat);
  EXPECT_GT(heat, 0.5 * heldHeat);
}

// The cooling body's temperature is state: a checkpoint carries it, and the resumed run steps on bitwise.
TEST(BodyHeat, ACoolingBodyResumesFromACheckpoint) {
  const SceneFile scene =
      parseScene(R"({"version": 1, "name": "cooling", "parameters": {"fluid.ambient_density": 1.2,
      "thermo.equation_of_state": "ideal_gas", "fluid.heat_diffusivity": 5e-4, "time.dt": 0.02,
      "remesh.spacing": 0.05, "velocity.solver": "treecode", "velocity.theta": 0.8},
    "emitters": [],
    "bodies": [{"type": "sphere", "radius": 0.2, "position": [0, 0, 0], "temperature": 393.15,
                "heat_capacity": 500, "density": 5}]})",
                 "cooling.json");
  World a;
  a.load(scene);
  for (int n = 0; n < 15; ++n) a.step();
  ArchiveWriter out;
  a.writeState(out);
  World b;
  b.load(scene);
  ArchiveReader in(out.bytes(), "state.ckpt");
  b.readState(in);
  EXPECT_EQ(b.bodies().bodies()[0].temperature, a.bodies().bodies()[0].temperature);
  for (int n = 0; n < 10; ++n) {
    a.step();
    b.step();
  }
  EXPECT_LT(a.bodies().bodies()[0].temperature, 393.15);
  EXPECT_EQ(b.bodies().bodies()[0].temperature, a.bodies().bodies()[0].temperature);
  auto state = [](const World& w) {  // the stats less their timings
    nlohmann::json j = w.statsJson();
    j.erase("stage_ms");
    j.erase("sdf_ms");
    return j.dump();
  };
  EXPECT_EQ(state(b), state(a));
}

TEST(BodyHeat, ABadTemperatureNamesTheFieldAndTheRange) {
  auto message = [](const nlohmann::json& body) {
    try {
      readBodies(nlohmann::json::array({body}), "scene.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string sphere =
      message({{"type", "sphere"}, {"radius", 0.1}, {"position", {0, 0, 0}}, {"temperature", -3}});
  const std::string capacity =
      message({{"type", "sphere"}, {"radius", 0.1}, {"position", {0, 0, 0}}, {"heat_capacity", 500}});
  EXPECT_NE(capacity.find("bodies[0].heat_capacity"), std::string::npos) << capacity;
  const std::string noDensity = message({{"type", "sphere"},
                                         {"radius", 0.1},
                                         {"position", {0, 0, 0}},
                                         {"temperature", 400},
                                         {"heat_capacity", 500}});
  EXPECT_NE(noDensity.find("bodies[0].density"), std::string::npos) << noDensity;
  EXPECT_NE(sphere.find("bodies[0].temperature"), std::string::npos) << sphere;
  const std::string plane =
      message({{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 1, 0}}, {"temperature", 0}});
  EXPECT_NE(plane.find("bodies[0].temperature"), std::string::npos) << plane;
  EXPECT_EQ(message({{"type", "sphere"}, {"radius", 0.1}, {"position", {0, 0, 0}}, {"temperature", 350}}),
            "no error");
}

}  // namespace
}  // namespace eddy
