// The World's step against physics: invariants of inviscid flow and the direction a heavy drop falls.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/emitters.h"
#include "sim/velocity/direct_solver.h"
#include "sim/world.h"

namespace eddy {
namespace {

SceneFile ringScene() {
  return parseScene(R"({"version": 1, "name": "ring",
    "parameters": {"time.dt": 0.01, "fluid.gravity": [0, 0, 0], "vorticity.baroclinic": 0, "grid.spacing": 0.04},
    "emitters": [{"type": "vortex_ring", "center": [0, 0, 0], "axis": [0, 1, 0], "ring_radius": 0.4,
                  "core_radius": 0.1, "circulation": 1.0, "vortons": 1200, "density_excess": 1.0}]})",
                    "ring.json");
}

SceneFile dropScene() {
  return parseScene(R"({"version": 1, "name": "drop",
    "parameters": {"time.dt": 0.01, "grid.spacing": 0.02, "fluid.ambient_density": 1000},
    "emitters": [{"type": "density_ball", "center": [0, 0.3, 0], "radius": 0.15, "density_excess": 300,
                  "spacing": 0.03}]})",
                    "drop.json");
}

TEST(World, InviscidRingConservesImpulseAndTotalVorticity) {
  World w;
  w.load(ringScene());
  const glm::vec3 p0 = w.stats().diagnostics.linearImpulse;
  const double expected = 1.0 * std::numbers::pi * 0.4 * 0.4;
  EXPECT_NEAR(p0.y, expected, 0.03 * expected);
  double absVorticity = 0.0;
  for (std::size_t i = 0; i < w.vortons().size(); ++i) {
    absVorticity += glm::length(w.vortons().vorticity[i]) * w.vortons().volume[i];
  }
  const double y0 = w.stats().diagnostics.centroid.y;
  for (int n = 0; n < 30; ++n) w.step();
  const glm::vec3 p1 = w.stats().diagnostics.linearImpulse;
  const double drift = glm::length(p1 - p0) / glm::length(p0);
  std::printf("ring: linear impulse drift %.3e over 30 steps, |sum omega V| / sum |omega| V = %.2e\n", drift,
              glm::length(w.stats().diagnostics.totalVorticity) / absVorticity);
  EXPECT_LT(drift, 5e-3);
  EXPECT_LT(glm::length(w.stats().diagnostics.totalVorticity), 1e-4 * absVorticity);
  // And the ring travels along its axis.
  EXPECT_GT(w.stats().diagnostics.centroid.y, y0 + 0.02);
}

TEST(World, HeavyDropFallsAlongGravityAndRollsUp) {
  World w;
  w.load(dropScene());
  const glm::vec3 c0 = w.stats().diagnostics.centroid;
  const double mass0 = w.stats().diagnostics.mass;
  EXPECT_NEAR(w.stats().gridMass, mass0, 1e-4 * mass0);
  EXPECT_TRUE(w.stats().surface.hasSurface);
  const double volume0 = w.stats().liquidVolume;
  EXPECT_NEAR(volume0, 4.0 / 3.0 * std::numbers::pi * std::pow(0.15, 3), 0.05 * volume0);
  for (int n = 0; n < 25; ++n) w.step();
  const Diagnostics& d = w.stats().diagnostics;
  EXPECT_LT(d.centroid.y, c0.y - 0.01) << "the drop must fall";
  EXPECT_LT(std::hypot(d.centroid.x - c0.x, d.centroid.z - c0.z), 1e-3) << "and fall straight";
  // Baroclinic generation makes a ring whose impulse points down (along g).
  EXPECT_LT(d.linearImpulse.y, 0.0f);
  EXPECT_LT(std::hypot(d.linearImpulse.x, d.linearImpulse.z), 1e-2 * std::abs(d.linearImpulse.y));
  EXPECT_GT(d.maxVorticity, 0.0);
  EXPECT_NEAR(w.stats().gridMass, mass0, 1e-4 * mass0);  // the splat keeps all the mass
}

TEST(World, SameSeedAndSceneGiveIdenticalStatsForOneAndTwoThreads) {
  auto run = [](int threads) {
    parallel::setThreadCount(threads);
    World w;
    w.load(dropScene(), 3);
    for (int n = 0; n < 5; ++n) w.step();
    nlohmann::json j = w.statsJson();
    j.erase("stage_ms");
    j.erase("sdf_ms");
    return j.dump();
  };
  const std::string one = run(1), two = run(2);
  parallel::setThreadCount(0);
  EXPECT_EQ(one, two);
}

SceneFile dropWithTracers(int tracers) {
  SceneFile s = dropScene();
  s.operations = nlohmann::json::parse(
      R"([{"type": "emit", "target": "tracers", "shape": "sphere", "center": [0, 0.2, 0], "radius": 0.4,
           "count": )" +
      std::to_string(tracers) + "}]");
  return s;
}

// With poisson the tracers' velocity grid comes from a second, coarser poisson solve (the vortons' lattice
// does not grow to the tracers' box): it must still match the direct law at the grid points, and the step
// must not depend on the thread count.
void tracerGridMatchesDirectAndIsThreadIndependent(const std::vector<std::string>& settings, double bound) {
  auto run = [&](int threads, double* error) {
    parallel::setThreadCount(threads);
    World w;
    w.load(dropWithTracers(3000), 2, settings);
    for (int n = 0; n < 4; ++n) w.step();
    const Vortons before = w.vortons();
    w.step();
    const UniformGrid<glm::vec3>* grid = w.frameView().velocity;
    EXPECT_NE(grid, nullptr);
    if (error && grid) {
      std::vector<glm::vec3> at;
      const GridShape sh = grid->shape();
      for (int k = 0; k < sh.nz; ++k)
        for (int j = 0; j < sh.ny; ++j)
          for (int i = 0; i < sh.nx; ++i) at.push_back(grid->geometry().position(i, j, k));
      std::vector<glm::vec3> want(at.size());
      DirectSolver d;
      d.computeVelocity(before, at, want);
      double e = 0.0, m = 0.0;
      for (std::size_t i = 0; i < at.size(); ++i) {
        const glm::dvec3 diff = glm::dvec3(grid->values()[i]) - glm::dvec3(want[i]);
        e += glm::dot(diff, diff);
        m += glm::dot(glm::dvec3(want[i]), glm::dvec3(want[i]));
      }
      *error = std::sqrt(e / m);
    }
    nlohmann::json j = w.statsJson();
    j.erase("stage_ms");
    j.erase("sdf_ms");
    double sum = 0.0;
    for (const glm::vec3& x : w.tracers().position) sum += double(x.x) + 2.0 * x.y + 3.0 * x.z;
    j["tracer_sum"] = sum;
    return j.dump();
  };
  double error = 0.0;
  const std::string one = run(1, nullptr), two = run(2, &error);
  parallel::setThreadCount(0);
  EXPECT_EQ(one, two);
  std::printf("tracer grid (%s) vs direct: relative RMS %.3e\n", settings.back().c_str(), error);
  EXPECT_LT(error, bound);
}

TEST(World, PoissonTracerGridMatchesDirectAndIsThreadIndependent) {
  tracerGridMatchesDirectAndIsThreadIndependent({"velocity.solver=poisson"}, 1.5e-2);
}

// Under the treecode the tracers' velocity grid is the treecode at the grid points: as accurate.
TEST(World, TreecodeTracerGridMatchesDirect) {
  tracerGridMatchesDirectAndIsThreadIndependent({"velocity.solver=treecode"}, 1e-3);
}

TEST(World, ParameterEditsTakeEffectOnTheNextStep) {
  World w;
  w.load(dropScene());
  w.parameters().assign("time.dt=0.002");
  w.step();
  EXPECT_DOUBLE_EQ(w.stats().dt, 0.002);
  EXPECT_NEAR(w.stats().time, 0.002, 1e-9);
}

// The step is min(time.dt, cfl min(core radius) / max|u|, cfl / max|grad u|) of the velocity at its start,
// here computed independently by the direct sum; with time.cfl = 0 it is time.dt.
TEST(World, CflCapsTheStep) {
  World w;
  w.load(ringScene(), 1, std::vector<std::string>{"time.dt=0.5", "time.cfl=0.1"});
  const Vortons& v = w.vortons();
  DirectSolver direct;
  std::vector<glm::vec3> u(v.size());
  std::vector<glm::mat3> g(v.size());
  direct.computeVelocity(v, v.position, u, g);
  double maxU = 0, maxG = 0, minR = 1e30;
  for (std::size_t i = 0; i < v.size(); ++i) {
    maxU = std::max(maxU, double(glm::length(u[i])));
    maxG = std::max(maxG, std::sqrt(double(glm::dot(g[i][0], g[i][0]) + glm::dot(g[i][1], g[i][1]) +
                                           glm::dot(g[i][2], g[i][2]))));
    minR = std::min(minR, double(v.radius[i]));
  }
  const double expected = std::min({0.5, 0.1 * minR / maxU, 0.1 / maxG});
  ASSERT_LT(expected, 0.05);  // the cap binds
  w.step();
  EXPECT_NEAR(w.stats().dt, expected, 1e-4 * expected);

  World uncapped;
  uncapped.load(ringScene(), 1, std::vector<std::string>{"time.dt=0.02", "time.cfl=0"});
  uncapped.step();
  EXPECT_EQ(uncapped.stats().dt, 0.02);
}

TEST(World, NonFiniteIsReportedNotPropagated) {
  World w;
  w.load(ringScene());
  Vortons v = w.vortons();
  v.vorticity[7] = glm::vec3(NAN, 0.0f, 0.0f);
  try {
    w.setVortons(v);
    FAIL();
  } catch (const NonFiniteError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stage 'velocity'"), std::string::npos) << m;
    EXPECT_NE(m.find("step 0"), std::string::npos) << m;
  }
}

TEST(World, SceneErrorsNameFileAndField) {
  World w;
  SceneFile s = ringScene();
  s.parameters["time.dt"] = 7.0;
  try {
    w.load(s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ring.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("parameters.time.dt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace eddy

namespace eddy {
namespace {

TEST(World, ViscousRingConservesTotalVorticityAndLosesEnstrophy) {
  World w;
  w.load(ringScene(), 1, std::vector<std::string>{"fluid.viscosity=0.002"});
  const double enstrophy0 = w.stats().diagnostics.enstrophy;
  double absVorticity = 0.0;
  for (std::size_t i = 0; i < w.vortons().size(); ++i) {
    absVorticity += glm::length(w.vortons().vorticity[i]) * w.vortons().volume[i];
  }
  for (int n = 0; n < 10; ++n) w.step();
  EXPECT_LT(w.stats().diagnostics.enstrophy, 0.999 * enstrophy0);  // viscosity dissipates
  EXPECT_LT(glm::length(w.stats().diagnostics.totalVorticity),
            1e-5 * absVorticity);  // PSE exchanges, never creates
  EXPECT_GT(w.profiler().currentFrameJson()["diffusion"].get<double>(), 0.0);
}

TEST(World, RemeshingKeepsImpulseAndMass) {
  World plain, remeshed;
  plain.load(dropScene());
  remeshed.load(dropScene(), 1, std::vector<std::string>{"remesh.period=5", "remesh.threshold=0"});
  for (int n = 0; n < 5; ++n) {
    plain.step();
    remeshed.step();  // step 5 remeshes onto the lattice after advecting
  }
  EXPECT_GT(remeshed.profiler().currentFrameJson()["remesh"].get<double>(), 0.0);
  EXPECT_NE(remeshed.vortons().size(), plain.vortons().size());
  // M4' conserves the total, first and second moments: the same mass and impulse as without remeshing.
  const Diagnostics& a = plain.stats().diagnostics;
  const Diagnostics& b = remeshed.stats().diagnostics;
  EXPECT_NEAR(b.mass, a.mass, 1e-4 * a.mass);
  EXPECT_NEAR(b.linearImpulse.y, a.linearImpulse.y, 1e-3 * std::abs(a.linearImpulse.y));
  double absVorticity = 0.0;  // the scale of total-vorticity errors: sum |omega| V
  for (std::size_t i = 0; i < plain.vortons().size(); ++i) {
    absVorticity += glm::length(plain.vortons().vorticity[i]) * plain.vortons().volume[i];
  }
  EXPECT_LT(glm::length(b.totalVorticity - a.totalVorticity), 1e-4 * absVorticity);
}

}  // namespace
}  // namespace eddy
