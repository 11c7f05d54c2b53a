// Heat, smoke and combustion against independent truths: the Gaussian heat kernel's spreading, exact
// conservation and the fuel-to-heat exchange. (The added-mass acceleration of a spherical thermal is a
// physics run: tests/sim/stability_test.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/stages/diffusion_stage.h"
#include "sim/thermo/thermo.h"
#include "sim/thermo/thermo_stages.h"
#include "sim/world.h"

namespace eddy {
namespace {

// Vortons on a lattice of spacing h filling the cube [-half, half]^3, without vorticity.
Vortons lattice(float h, float half, float radius) {
  Vortons v;
  const int n = int(std::lround(half / h));
  for (int k = -n; k <= n; ++k)
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i) v.add(h * glm::vec3(i, j, k), glm::vec3(0.0f), radius, h * h * h);
  return v;
}

// Per-axis variance of T about the origin: sum T V |x|^2 / (3 sum T V).
double variance(const Vortons& v) {
  double m0 = 0.0, m2 = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double w = v.temperature[i] * v.volume[i];
    m0 += w;
    m2 += w * double(glm::dot(v.position[i], v.position[i]));
  }
  return m2 / (3.0 * m0);
}

TEST(Heat, GaussianBlobSpreadsAsTheHeatKernelAndConservesHeat) {
  const float h = 0.02f;
  SimState state;
  state.vortons = lattice(h, 0.26f, 1.5f * h);
  Vortons& v = state.vortons;
  const double s0 = 0.05 * 0.05;
  for (std::size_t i = 0; i < v.size(); ++i)
    v.temperature[i] = 40.0 * std::exp(-double(glm::dot(v.position[i], v.position[i])) / (2.0 * s0));
  ThermoSettings thermo;
  const double heat0 = thermoTotals(v, thermo).heat;
  const double var0 = variance(v);

  ParameterSet p;
  World::declareParameters(p);
  const double kappa = 1e-3;
  p.setReal("fluid.heat_diffusivity", kappa);
  DiffusionStage diffusion;
  diffusion.configure(p);
  Profiler profiler;
  const double dt = 0.05;
  const int steps = 10;
  for (int s = 0; s < steps; ++s) {
    StepContext context{profiler, dt};
    diffusion.run(state, context);
  }
  const double t = dt * steps;
  // The heat kernel: every component's variance grows by 2 kappa t (here 40 % of the initial one).
  const double grown = variance(v) - var0, expected = 2.0 * kappa * t;
  EXPECT_NEAR(grown / expected, 1.0, 0.02)
      << "variance grew by " << grown << " m^2, heat kernel " << expected;
  const double heat1 = thermoTotals(v, thermo).heat;
  std::printf("variance growth %.5f of 2 kappa t; heat drift %.2e relative\n", grown / expected,
              std::abs(heat1 - heat0) / heat0);
  EXPECT_LT(std::abs(heat1 - heat0) / heat0, 1e-8) << "heat " << heat0 << " -> " << heat1 << " J";
}

TEST(Combustion, BurnedFuelTimesHeatOfCombustionIsTheHeatReleasedExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vortons v;
  for (int i = 0; i < 20000; ++i) {
    v.add(glm::vec3(float(u(rng)), float(u(rng)), float(u(rng))), glm::vec3(0.0f), 0.02f, 8e-6f);
    v.fuel.back() = 0.1 * u(rng);
    v.temperature.back() = 1500.0 * u(rng);  // about a fifth below the ignition temperature
    v.smoke.back() = 0.01 * u(rng);
  }
  ThermoSettings thermo;
  thermo.ambientDensity = 1.2;
  CombustionSettings burn;
  burn.activationTemperature = 2000.0;
  const Vortons before = v;
  const ThermoTotals t0 = thermoTotals(v, thermo);
  std::vector<float> sources;
  const ReactionTotals r = react(v, 0.01, thermo, burn, &sources);
  const ThermoTotals t1 = thermoTotals(v, thermo);

  const double burned = t0.fuel - t1.fuel, released = t1.heat - t0.heat;
  ASSERT_GT(burned, 0.0);
  std::printf("heat released vs fuel burned x heat: %.2e relative\n",
              std::abs(released - burned * burn.heat) / released);
  EXPECT_LT(std::abs(released - burned * burn.heat) / released, 1e-9)
      << "heat released " << released << " J, fuel burned " << burned << " kg x " << burn.heat << " J/kg";
  EXPECT_LT(std::abs(r.heatReleased - r.fuelBurned * burn.heat) / r.heatReleased, 1e-12);
  EXPECT_LT(std::abs(r.fuelBurned - burned) / burned, 1e-9);
  EXPECT_NEAR((t1.smoke - t0.smoke) / (burn.smokeYield * burned), 1.0, 1e-9);

  std::size_t below = 0, lit = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double absolute = thermo.ambientTemperature + before.temperature[i];
    if (absolute < burn.ignitionTemperature) {
      ++below;
      EXPECT_EQ(v.fuel[i], before.fuel[i]);
      EXPECT_EQ(v.temperature[i], before.temperature[i]);
      EXPECT_EQ(v.flame[i], 0.0f);
      EXPECT_EQ(sources[i], 0.0f);
    } else {
      ++lit;
      // dY/dt = -k Y at the step's temperature, integrated exactly.
      const double k = burn.rate * std::exp(-burn.activationTemperature / absolute);
      EXPECT_NEAR(v.fuel[i], before.fuel[i] * std::exp(-k * 0.01), 1e-15);
      EXPECT_GT(sources[i], 0.0f);  // burned gas expands
    }
  }
  EXPECT_GT(below, 2000u);
  EXPECT_EQ(lit, r.burning);
}

TEST(Combustion, BurnsOutCompletelyAndNeverGoesNegative) {
  Vortons v;
  v.add(glm::vec3(0.0f), glm::vec3(0.0f), 0.02f, 8e-6f);
  v.fuel[0] = 0.05;
  v.temperature[0] = 800.0;
  ThermoSettings thermo;
  CombustionSettings burn;
  burn.rate = 1e5;  // k dt = 1000: all of it in one step
  const ReactionTotals r = react(v, 0.01, thermo, burn, nullptr);
  EXPECT_GE(v.fuel[0], 0.0);
  EXPECT_LT(v.fuel[0], 1e-300);
  EXPECT_NEAR(v.temperature[0], 800.0 + 0.05 * burn.heat / thermo.heatCapacity, 1e-9);
  EXPECT_NEAR(r.fuelBurned / (thermo.ambientDensity * 0.05 * v.volume[0]), 1.0, 1e-12);
}

TEST(ThermoInput, RejectsIgnitionAtOrBelowAmbientNegativeDiffusivityAndUnknownFields) {
  auto load = [](const std::string& text) {
    World w;
    w.load(parseScene(text, "bad.json"));
  };
  try {
    load(R"({"version": 1, "name": "x", "parameters": {"combustion.ignition_temperature": 250},
             "emitters": [{"type": "explosion", "center": [0, 0, 0], "radius": 0.1, "fuel": 0.05,
                           "spacing": 0.05}]})");
    FAIL() << "an ignition temperature below ambient was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("combustion.ignition_temperature"), std::string::npos) << e.what();
  }
  try {
    load(R"({"version": 1, "name": "x", "parameters": {"fluid.heat_diffusivity": -1e-3}})");
    FAIL() << "a negative diffusivity was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fluid.heat_diffusivity"), std::string::npos) << e.what();
  }
  try {
    load(R"({"version": 1, "name": "x", "emitters": [{"type": "thermal", "center": [0, 0, 0],
             "radius": 0.1, "temprature": 30, "spacing": 0.05}]})");
    FAIL() << "a thermal without its temperature (and with an unknown field) was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("emitters[0]"), std::string::npos) << e.what();
  }
  try {
    load(R"({"version": 1, "name": "x", "parameters": {"thermo.equation_of_state": "van_der_waals"}})");
    FAIL() << "an unknown equation of state was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("thermo.equation_of_state"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace eddy
