// Long runs against physics: invariants of inviscid rings, the viscous energy budget, a solenoidal particle
// field, leapfrogging rings, bounded shipped scenes, and the health stop. Each prints what it measured.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/dynamics/vorticity_projection.h"
#include "sim/world.h"

namespace eddy {
namespace {

std::string ring(double y, double R, double a, double gamma, int vortons) {
  return R"({"type": "vortex_ring", "center": [0, )" + std::to_string(y) + R"(, 0], "axis": [0, 1, 0],
      "ring_radius": )" +
         std::to_string(R) + R"(, "core_radius": )" + std::to_string(a) + R"(, "circulation": )" +
         std::to_string(gamma) + R"(, "vortons": )" + std::to_string(vortons) + R"(, "density_excess": 1.0})";
}

SceneFile scene(const std::string& parameters, const std::string& emitters) {
  return parseScene(R"({"version": 1, "name": "stability", "parameters": {"fluid.gravity": [0, 0, 0],
      "vorticity.baroclinic": 0, )" +
                        parameters + R"(}, "emitters": [)" + emitters + "]}",
                    "stability.json");
}

// |omega|-weighted RMS distance of the vortons from the ring's core circle (radius = the weighted mean
// distance from the y axis, at the weighted mean height): the core radius a of a Gaussian core
// omega ~ exp(-s^2 / a^2).
struct RingShape {
  double radius = 0, core = 0, height = 0;
};
RingShape ringShape(const Vortons& v, double yMin = -1e30, double yMax = 1e30) {
  double w = 0, r = 0, y = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v.position[i].y < yMin || v.position[i].y > yMax) continue;
    const double wi = glm::length(v.vorticity[i]) * v.volume[i];
    w += wi;
    r += wi * std::hypot(v.position[i].x, v.position[i].z);
    y += wi * v.position[i].y;
  }
  RingShape s;
  if (!(w > 0)) return s;
  s.radius = r / w;
  s.height = y / w;
  double s2 = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v.position[i].y < yMin || v.position[i].y > yMax) continue;
    const double wi = glm::length(v.vorticity[i]) * v.volume[i];
    const double dr = std::hypot(v.position[i].x, v.position[i].z) - s.radius;
    const double dy = v.position[i].y - s.height;
    s2 += wi * (dr * dr + dy * dy);
  }
  s.core = std::sqrt(s2 / w);
  return s;
}

// An inviscid thin ring (a/R = 0.1, remeshed) over 2000 steps and more than 10 R of travel.
TEST(Stability, InviscidThinRingConservesEnergyImpulseAndCore) {
  const double R = 1.0, a = 0.1;
  World w;
  w.load(scene(R"("time.dt": 0.015, "velocity.solver": "treecode", "grid.spacing": 0.1,
                  "surface.max_distance": 0.3)",
               ring(0.0, R, a, 1.0, 4000)));
  const double e0 = w.stats().diagnostics.kineticEnergy;
  const glm::dvec3 p0 = glm::dvec3(w.stats().diagnostics.linearImpulse);
  const RingShape s0 = ringShape(w.vortons());
  const double y0 = w.stats().diagnostics.centroid.y;
  double worstE = 0, worstP = 0;
  for (int n = 1; n <= 2000; ++n) {
    w.step();
    const double e = w.stats().diagnostics.kineticEnergy;
    worstE = std::max(worstE, std::abs(e - e0) / e0);
    worstP =
        std::max(worstP, glm::length(glm::dvec3(w.stats().diagnostics.linearImpulse) - p0) / glm::length(p0));
  }
  const RingShape s1 = ringShape(w.vortons());
  const double travel = (w.stats().diagnostics.centroid.y - y0) / R;
  std::printf(
      "thin ring: %d steps, t = %.2f s, travel %.2f R, max |dE/E0| %.3e, max |dP|/|P0| %.3e, core "
      "%.4f -> %.4f (%.2f%%), %zu vortons\n",
      2000, w.stats().time, travel, worstE, worstP, s0.core, s1.core, 100.0 * (s1.core - s0.core) / s0.core,
      w.vortons().size());
  EXPECT_GE(travel, 10.0);
  EXPECT_LT(worstE, 0.01);
  EXPECT_LT(worstP, 0.005);
  EXPECT_LT(std::abs(s1.core - s0.core) / s0.core, 0.10);
}

// dE/dt = -nu rho0 sum |omega|^2 V (free space, incompressible) for a viscous ring, sampled between
// remeshes (central differences of E over one step; the identity is about the continuous dynamics, and the
// remesh's own small dissipation is bounded by the inviscid test above).
TEST(Stability, ViscousRingEnergyBudgetCloses) {
  const double nu = 0.004, rho0 = 1000.0;
  World w;
  w.load(
      scene(R"("time.dt": 0.01, "fluid.viscosity": 0.004, "grid.spacing": 0.04, "surface.max_distance": 0.2)",
            ring(0.0, 0.4, 0.1, 1.0, 1500)));
  const int period = int(w.parameters().integer("remesh.period"));
  double worst = 0;
  int samples = 0;
  double prevE = w.stats().diagnostics.kineticEnergy, prevEns = w.stats().diagnostics.enstrophy;
  for (int n = 1; n <= 300; ++n) {
    w.step();
    const double e = w.stats().diagnostics.kineticEnergy;
    const double ens = w.stats().diagnostics.enstrophy;
    const double dt = w.stats().dt;
    const int phase = n % period;
    // Sample the step that starts and ends inside one remesh period (no remesh in (n-1, n]).
    if (phase != 0 && n > period) {
      const double measured = (e - prevE) / dt;
      // The rate at mid-step: the enstrophy averaged over the step's two ends.
      const double predicted = -nu * rho0 * 0.5 * (ens + prevEns);
      const double err = std::abs(measured - predicted) / std::abs(predicted);
      if (n % 50 == 3)
        std::printf("viscous ring: step %d dE/dt %.4f predicted %.4f (err %.2f%%)\n", n, measured, predicted,
                    100 * err);
      worst = std::max(worst, err);
      ++samples;
    }
    prevE = e;
    prevEns = ens;
  }
  std::printf("viscous ring: %d samples, worst relative error of dE/dt %.3f%%\n", samples, 100 * worst);
  EXPECT_GT(samples, 200);
  EXPECT_LT(worst, 0.05);
}

// After 1000 steps the particle vorticity is still (nearly) solenoidal, measured between projections.
TEST(Stability, ParticleVorticityStaysSolenoidal) {
  World w;
  w.load(scene(R"("time.dt": 0.01, "velocity.solver": "treecode", "grid.spacing": 0.04,
                  "surface.max_distance": 0.2)",
               ring(0.0, 0.4, 0.1, 1.0, 1500)));
  const int period = int(w.parameters().integer("remesh.period"));
  for (int n = 0; n < 1000 + period / 2; ++n) w.step();
  float h = 0.0f;
  for (float r : w.vortons().radius) h = std::max(h, r);
  const double ratio = latticeDivergenceRatio(w.vortons(), h);
  std::printf("solenoidal: ||div w|| / (||w|| / h) = %.3e after %lld steps (h = %.4f m)\n", ratio,
              (long long)w.stats().step, h);
  EXPECT_LT(ratio, 1e-2);
}

// Two equal coaxial rings leapfrog: the rear ring shrinks, speeds up and passes through the front one.
TEST(Stability, CoaxialRingsLeapfrog) {
  World w;
  w.load(scene(R"("time.dt": 0.02, "velocity.solver": "treecode", "grid.spacing": 0.05,
                  "surface.max_distance": 0.2)",
               ring(0.0, 1.0, 0.15, 1.0, 1500) + "," + ring(1.0, 1.0, 0.15, 1.0, 1500)));
  // Split the vortons into the two rings by their radius from the axis at each sample: at a pass the
  // passing ring is the smaller one. Track which ring leads.
  int passes = 0, lastLeader = 0;
  for (int n = 0; n < 4000 && passes < 3; ++n) {
    w.step();
    if (n % 10 != 0) continue;
    // Separate by height around the midpoint between the extremes of the vorticity.
    const Vortons& v = w.vortons();
    double lo = 1e30, hi = -1e30;
    for (std::size_t i = 0; i < v.size(); ++i) {
      lo = std::min(lo, double(v.position[i].y));
      hi = std::max(hi, double(v.position[i].y));
    }
    const double mid = ringShape(v).height;
    const RingShape below = ringShape(v, lo - 1, mid), above = ringShape(v, mid, hi + 1);
    // The leading (upper) ring is the larger one between passes; a pass flips which is larger.
    const int leader = above.radius > below.radius ? 1 : -1;
    if (lastLeader != 0 && leader != lastLeader) {
      ++passes;
      std::printf("leapfrog: pass %d at t = %.2f s (radii %.3f / %.3f)\n", passes, w.stats().time,
                  below.radius, above.radius);
    }
    lastLeader = leader;
  }
  EXPECT_GE(passes, 3);
}

// The shipped scenes stay physical over 1000 steps: energy never negative, enstrophy bounded.
class ShippedScene : public ::testing::TestWithParam<const char*> {};
TEST_P(ShippedScene, StaysBoundedFor1000Steps) {
  World w;
  w.load(loadSceneFile(std::string(EDDY_ASSET_DIR) + "/scenes/" + GetParam() + ".json"));
  double maxEns = w.stats().diagnostics.enstrophy, minE = 0, maxW = w.stats().diagnostics.maxVorticity;
  double ens100 = 0;
  for (int n = 1; n <= 1000; ++n) {
    w.step();
    const Diagnostics& d = w.stats().diagnostics;
    minE = std::min(minE, d.kineticEnergy);
    maxEns = std::max(maxEns, d.enstrophy);
    maxW = std::max(maxW, d.maxVorticity);
    if (n == 100) ens100 = d.enstrophy;
  }
  std::printf(
      "%s: t = %.2f s, min E %.3e, max enstrophy %.3e (at step 100: %.3e), max |w| %.3e, %zu vortons\n",
      GetParam(), w.stats().time, minE, maxEns, ens100, maxW, w.vortons().size());
  EXPECT_GE(minE, 0.0);
  // Bounded: no growth by more than 10x over what the scene has after its start-up.
  EXPECT_LT(maxEns, 10.0 * std::max(ens100, 1e-12));
}
INSTANTIATE_TEST_SUITE_P(Scenes, ShippedScene, ::testing::Values("falling-drop", "vortex-ring", "jet"));

// A run forced unstable (huge dt, no remeshing, no CFL cap) stops at the health check, naming the step and
// the quantity.
TEST(Stability, HealthStopFiresOnAnUnstableRun) {
  World w;
  w.load(scene(R"("time.dt": 1.0, "time.cfl": 0, "remesh.period": 0, "grid.spacing": 0.04,
                  "surface.max_distance": 0.2)",
               ring(0.0, 0.4, 0.1, 1.0, 1500)));
  try {
    for (int n = 0; n < 50; ++n) w.step();
    FAIL() << "the run did not stop";
  } catch (const UnstableError& e) {
    const std::string m = e.what();
    std::printf("health stop: %s\n", m.c_str());
    EXPECT_NE(m.find("stage 'health'"), std::string::npos) << m;
    EXPECT_NE(m.find("at step "), std::string::npos) << m;
    EXPECT_TRUE(m.find("kinetic_energy") != std::string::npos || m.find("dt = ") != std::string::npos) << m;
  }
}

}  // namespace
}  // namespace eddy
