// The free-surface liquid's long runs (the physics label): Martin & Moyce's dam break, its volume over 10 s,
// Rayleigh's drop oscillation with Lamb's viscous damping, Huppert's viscous gravity current, a ball
// plunged into water, and the Young-Laplace rest of a drop.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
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

// Martin & Moyce (1952), a column of width a and height 2a: the surge front Z = x / a at T = t sqrt(2 g / a).
// An ideal fluid runs ahead of the experiment's front, which lags from the gate's removal and from the
// floor's friction on the thin toe (neither is in the model): Eddy's front is within 10% at the first
// point, and ahead by at most 22% later, converged (the same front at a/16 and a/32). Ritter's ideal
// shallow-water front speed 2 sqrt(g 2a), dZ/dT = 2, bounds its speed.
TEST(Liquid, DamBreakFrontAgainstMartinAndMoyce) {
  const double a = 0.1, h = a / 16.0, g = 9.81;
  World w;
  w.load(parse(boxScene("[0.6, 0.25, " + std::to_string(2 * h) + "]",
                        "[0.1, 0.2, " + std::to_string(2 * h) + "]", h, R"(, "time.dt": 0.002)")));
  const double ref[][2] = {{0.41, 1.11}, {0.84, 1.22}, {1.19, 1.44}, {1.43, 1.67}, {1.63, 1.89},
                           {1.83, 2.11}, {1.98, 2.33}, {2.20, 2.56}, {2.32, 2.78}, {2.51, 3.00},
                           {2.65, 3.22}, {2.83, 3.44}, {2.98, 3.67}};
  std::vector<double> T{0.0}, Z{a / a};
  while (T.back() < 3.05) {
    w.step();
    std::vector<float> x;
    for (const glm::vec3& p : w.vortons().position) x.push_back(p.x);
    std::nth_element(x.begin(), x.end() - 3, x.end());
    T.push_back(w.stats().time * std::sqrt(2 * g / a));
    Z.push_back(*(x.end() - 3) / a);
  }
  double worst = 0.0;
  for (const auto& r : ref) {
    const std::size_t i = std::size_t(std::lower_bound(T.begin(), T.end(), r[0]) - T.begin());
    const double f = (r[0] - T[i - 1]) / (T[i] - T[i - 1]);
    const double z = Z[i - 1] + f * (Z[i] - Z[i - 1]);
    const double error = (z - r[1]) / r[1];
    std::printf("dam break T = %.2f: Z = %.3f, Martin & Moyce %.2f (%+.1f%%)\n", r[0], z, r[1], 100 * error);
    worst = std::max(worst, std::abs(error));
    if (r[0] < 0.5) {
      EXPECT_LE(std::abs(error), 0.10);
    } else {
      EXPECT_GE(error, 0.0);
      EXPECT_LE(error, 0.22);
    }
  }
  for (std::size_t i = 10; i < T.size(); i += 10) EXPECT_LE((Z[i] - Z[i - 10]) / (T[i] - T[i - 10]), 2.0);
  std::printf("dam break: worst front error %.1f%% at T <= 3\n", 100 * worst);
}

// Volume: the liquid inside the SDF over 10 s of a dam break, net within 1%. Thin sheets of the splash
// (under half a cell) fall below the surface threshold for a while: the largest dip is reported and held.
TEST(Liquid, DamBreakKeepsItsVolume) {
  const double a = 0.1, h = a / 16.0;
  World w;
  w.load(parse(boxScene("[0.6, 0.25, " + std::to_string(2 * h) + "]",
                        "[0.1, 0.2, " + std::to_string(2 * h) + "]", h, R"(, "time.dt": 0.005)")));
  const double v0 = w.stats().liquidVolume;
  double worst = 0.0;
  while (w.stats().time < 10.0 - 1e-9) {
    w.step();
    worst = std::max(worst, std::abs(w.stats().liquidVolume / v0 - 1.0));
  }
  const double net = w.stats().liquidVolume / v0 - 1.0;
  std::printf("dam break volume over %.1f s (%lld steps): net %+.2f%%, largest excursion %.2f%%\n",
              w.stats().time, static_cast<long long>(w.stats().step), 100 * net, 100 * worst);
  EXPECT_LE(std::abs(net), 0.01);
  EXPECT_LE(worst, 0.04);
}

// A ball of viscous liquid released just above a no-slip floor spreads as Huppert's (1982) axisymmetric
// viscous gravity current: once the spreading is slow (lubrication flow), its front is at
// r_N = 0.894 (g q^3 / (3 nu))^(1/8) t^(1/8) for a volume q. The front is the 99.5th percentile of the
// particles' distance from the axis; it is checked within 6% for 0.5 s <= t <= 3 s, and its growth exponent
// against 1/8.
TEST(Liquid, ViscousDropSpreadsAsHuppertsGravityCurrent) {
  const double R = 0.06, nu = 5e-3, g = 9.81;
  World w;
  w.load(parse(R"({"version": 1, "name": "huppert", "parameters": {"liquid.model": "flip",
    "liquid.density": 1400, "liquid.viscosity": 0.005, "liquid.walls": "no_slip", "liquid.spacing": 0.01,
    "liquid.domain_min": [-0.2, 0, -0.2], "liquid.domain_max": [0.2, 0.2, 0.2], "fluid.ambient_density": 1.2,
    "time.dt": 0.01, "time.cfl": 1.0},
    "emitters": [{"type": "liquid_ball", "center": [0, 0.07, 0], "radius": 0.06}]})"));
  const double q = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const double scale = 0.894 * std::pow(g * q * q * q / (3.0 * nu), 0.125);
  std::vector<double> times, fronts;
  double next = 0.5, worst = 0.0;
  std::printf("viscous drop against Huppert:");
  while (w.stats().time < 3.0) {
    w.step();
    if (w.stats().time < next) continue;
    next += 0.5;
    std::vector<float> r;
    for (const glm::vec3& p : w.vortons().position) r.push_back(std::hypot(p.x, p.z));
    std::sort(r.begin(), r.end());
    const double t = w.stats().time, front = r[std::size_t(0.995 * double(r.size() - 1))];
    const double huppert = scale * std::pow(t, 0.125);
    worst = std::max(worst, std::abs(front / huppert - 1.0));
    times.push_back(t);
    fronts.push_back(front);
    std::printf(" t %.2f: %.4f m (%+.1f%%)", t, front, 100 * (front / huppert - 1));
  }
  const double exponent = std::log(fronts.back() / fronts.front()) / std::log(times.back() / times.front());
  std::printf("; growth exponent %.3f (1/8)\n", exponent);
  EXPECT_LT(worst, 0.06);
  EXPECT_NEAR(exponent, 0.125, 0.03);
}

// A kinematic ball plunged into still water and held there: the water it displaces raises the level by
// V / A (Archimedes' displacement), no particle is ever inside the moving ball, and the liquid keeps its
// volume.
TEST(Liquid, PlungedBallRaisesTheLevelByItsVolume) {
  const double R = 0.05, side = 0.3, depth = 0.12;
  World w;
  w.load(parse(R"({"version": 1, "name": "plunge", "parameters": {"liquid.model": "flip",
    "liquid.spacing": 0.01, "liquid.domain_min": [-0.15, 0, -0.15], "liquid.domain_max": [0.15, 0.25, 0.15],
    "fluid.ambient_density": 1.2, "time.dt": 0.01, "time.cfl": 1.0, "walls.panel_spacing": 0.01},
    "bodies": [{"type": "sphere", "name": "plunger", "radius": 0.05, "motion": "kinematic",
      "keyframes": [{"time": 0.0, "position": [0, 0.22, 0]}, {"time": 0.4, "position": [0, 0.06, 0]}]}],
    "emitters": [{"type": "liquid_box", "min": [-0.15, 0, -0.15], "max": [0.15, 0.12, 0.15]}]})"));
  auto meanHeight = [&] {
    const std::vector<float> heights = surfaceHeights(w.sdf());
    double sum = 0.0;
    for (float y : heights) sum += y;
    return sum / double(heights.size());
  };
  const double level0 = meanHeight(), volume0 = w.stats().liquidVolume;
  std::size_t inside = 0;
  double worstVolume = 0.0, rise = 0.0;
  int samples = 0;
  while (w.stats().time < 1.4) {
    w.step();
    const glm::vec3 c = w.bodies().bodies()[0].position;
    for (const glm::vec3& p : w.vortons().position)
      if (glm::length(p - c) < float(R)) ++inside;
    worstVolume = std::max(worstVolume, std::abs(w.stats().liquidVolume / volume0 - 1.0));
    if (w.stats().time > 0.8) {  // the ball at rest: the level's mean over the sloshing
      rise += meanHeight() - level0;
      ++samples;
    }
  }
  rise /= double(samples);
  const double expected = 4.0 / 3.0 * std::numbers::pi * R * R * R / (side * side);
  std::printf(
      "plunged ball: level rises %.2f mm against V / A = %.2f mm (%+.1f%%), %zu particle-steps inside the "
      "ball, "
      "largest volume change %.2f%%, depth %.2f m\n",
      1e3 * rise, 1e3 * expected, 100 * (rise / expected - 1), inside, 100 * worstVolume, depth);
  EXPECT_EQ(inside, 0u);
  EXPECT_NEAR(rise / expected, 1.0, 0.2);
  EXPECT_LT(worstVolume, 0.02);
}

// Dynamic balls in still water, moved by the liquid's pressure: one of half the water's density floats
// half submerged (Archimedes: its centre at the level, where it bobs about it), one of twice the water's
// sinks and rests on the floor; the level rises by the volume they displace.
TEST(Liquid, BallsFloatAtArchimedesDepthOrSinkToTheFloor) {
  const float R = 0.05f;
  World w;
  w.load(parse(R"({"version": 1, "name": "float", "parameters": {"liquid.model": "flip",
    "liquid.spacing": 0.01, "liquid.domain_min": [-0.2, 0, -0.12], "liquid.domain_max": [0.2, 0.2, 0.12],
    "fluid.ambient_density": 1.2, "time.dt": 0.01, "time.cfl": 1.0, "walls.panel_spacing": 0.01},
    "bodies": [{"type": "sphere", "name": "light", "radius": 0.05, "motion": "dynamic", "density": 500,
                "position": [-0.1, 0.12, 0]},
               {"type": "sphere", "name": "heavy", "radius": 0.05, "motion": "dynamic", "density": 2000,
                "position": [0.1, 0.12, 0]}],
    "emitters": [{"type": "liquid_box", "min": [-0.2, 0, -0.12], "max": [0.2, 0.12, 0.12]}]})"));
  double offset = 0.0, level = 0.0;
  int samples = 0;
  std::size_t inside = 0;
  while (w.stats().time < 1.6) {
    w.step();
    const std::vector<Body>& b = w.bodies().bodies();
    for (const glm::vec3& p : w.vortons().position)
      for (const Body& ball : b)
        if (glm::length(p - ball.position) < R) ++inside;
    if (w.stats().time < 0.5) continue;
    // The level away from the balls: the mean of the columns more than 2R from both, each column's topmost
    // crossing of the SDF.
    const UniformGrid<float>& sdf = w.sdf();
    double sum = 0.0;
    int count = 0;
    for (int k = 0; k < sdf.nz(); ++k)
      for (int i = 0; i < sdf.nx(); ++i) {
        const glm::vec3 x = sdf.position(i, 0, k);
        bool far = true;
        for (const Body& ball : b)
          far = far &&
                glm::length(glm::vec2(x.x, x.z) - glm::vec2(ball.position.x, ball.position.z)) > 2.0f * R;
        if (!far) continue;
        for (int j = sdf.ny() - 2; j >= 0; --j) {
          const float lo = sdf.at(i, j, k), hi = sdf.at(i, j + 1, k);
          if (lo < 0.0f && hi >= 0.0f) {
            sum += sdf.position(i, j, k).y + sdf.spacing() * lo / (lo - hi);
            ++count;
            break;
          }
        }
      }
    const double here = sum / double(count);
    level += here;
    offset += (double(b[0].position.y) - here) / double(R);
    ++samples;
  }
  offset /= double(samples);
  level /= double(samples);
  const Body& heavy = w.bodies().bodies()[1];
  std::printf(
      "floating ball: centre %+.3f R from the level (Archimedes: 0), level %.4f m; heavy ball at y = %.4f m "
      "(resting: %.4f), speed %.4f m/s; %zu particle-steps inside a ball\n",
      offset, level, heavy.position.y, R + 0.0025f, glm::length(heavy.velocity), inside);
  EXPECT_NEAR(offset, 0.0, 0.2);
  EXPECT_NEAR(heavy.position.y, R + 0.0025f, 0.002f);
  EXPECT_LT(glm::length(heavy.velocity), 0.02f);
  EXPECT_EQ(inside, 0u);
}

// The wobbling drop's l = 2 oscillation, run for `duration` seconds: the zero crossings of its elongation
// (its second moment along y less that across, m^2), the times and sizes of its extremes, and the
// least-squares decay rate of the extremes (1/s).
struct Wobble {
  double release = 0.0;
  std::vector<double> crossings, peakTimes, peaks;
  double decayRate() const {
    double mt = 0.0, ml = 0.0;
    for (std::size_t i = 0; i < peaks.size(); ++i) {
      mt += peakTimes[i];
      ml += std::log(peaks[i]);
    }
    mt /= double(peaks.size());
    ml /= double(peaks.size());
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < peaks.size(); ++i) {
      num += (peakTimes[i] - mt) * (std::log(peaks[i]) - ml);
      den += (peakTimes[i] - mt) * (peakTimes[i] - mt);
    }
    return -num / den;
  }
};

Wobble wobble(double duration, const std::vector<std::string>& overrides = {}) {
  World w;
  w.load(loadSceneFile(std::string(EDDY_ASSET_DIR) + "/scenes/wobbling-drop.json"), 1, overrides);
  auto elongation = [&] {
    const Vortons& v = w.vortons();
    glm::dvec3 c(0.0), m(0.0);
    for (const glm::vec3& p : v.position) c += glm::dvec3(p);
    c /= double(v.size());
    for (const glm::vec3& p : v.position) {
      const glm::dvec3 d = glm::dvec3(p) - c;
      m += d * d;
    }
    return (m.y - 0.5 * (m.x + m.z)) / double(v.size());
  };
  Wobble r;
  std::vector<double> t{0.0}, q{elongation()};
  r.release = q.front();
  while (t.back() < duration) {
    w.step();
    t.push_back(w.stats().time);
    q.push_back(elongation());
    const std::size_t n = q.size();
    if ((q[n - 2] > 0.0) != (q[n - 1] > 0.0))
      r.crossings.push_back(t[n - 2] + (t[n - 1] - t[n - 2]) * q[n - 2] / (q[n - 2] - q[n - 1]));
    if (n >= 3 && std::abs(q[n - 2]) > std::abs(q[n - 3]) && std::abs(q[n - 2]) >= std::abs(q[n - 1])) {
      r.peakTimes.push_back(t[n - 2]);
      r.peaks.push_back(std::abs(q[n - 2]));
    }
  }
  return r;
}

// The l = 2 oscillation of a drop in zero gravity (wobbling-drop): Rayleigh's omega^2 = 8 sigma / (rho R^3)
// with the outer fluid's correction 24 sigma / (R^3 (3 rho + 2 rho_o)); the period within 10%, and the
// amplitude decays. With a viscosity the amplitude decays as exp(-t / tau), Lamb's tau = R^2 / ((l - 1)
// (2 l + 1) nu) = R^2 / (5 nu) for a weakly damped drop (omega tau >> 1; here about 12): the rate the
// viscosity adds to the inviscid run's (the transfer's own small damping) within 15% of 1 / tau.
TEST(Liquid, WobblingDropHasRayleighsPeriodAndLambsDamping) {
  const double sigma = 0.07, rho = 1000.0, rhoOut = 1.2, R = 0.01, nu = 4e-5;
  const double period = 2 * std::numbers::pi / std::sqrt(24 * sigma / (R * R * R * (3 * rho + 2 * rhoOut)));
  const Wobble inviscid = wobble(0.75);
  ASSERT_GE(inviscid.crossings.size(), 4u);
  const std::vector<double>& c = inviscid.crossings;
  const double measured = 2.0 * (c.back() - c.front()) / double(c.size() - 1);
  std::printf("wobbling drop: period %.4f s, Rayleigh %.4f s (%+.1f%%); elongation %.3e at release, peaks",
              measured, period, 100 * (measured / period - 1), inviscid.release);
  for (double p : inviscid.peaks) std::printf(" %.3e", p);
  std::printf("\n");
  EXPECT_NEAR(measured / period, 1.0, 0.10);
  ASSERT_GE(inviscid.peaks.size(), 5u);
  EXPECT_LT(inviscid.peaks.back(), inviscid.release);

  const Wobble viscous = wobble(0.75, {"liquid.viscosity=" + std::to_string(nu)});
  ASSERT_GE(viscous.peaks.size(), 5u);
  const double lamb = 5.0 * nu / (R * R);
  const double added = viscous.decayRate() - inviscid.decayRate();
  std::printf(
      "viscous drop (nu %.0e m^2/s): decay rate %.3f /s, inviscid %.3f /s, added %.3f /s against Lamb's "
      "5 nu / R^2 = %.3f /s (%+.1f%%)\n",
      nu, viscous.decayRate(), inviscid.decayRate(), added, lamb, 100 * (added / lamb - 1));
  EXPECT_NEAR(added / lamb, 1.0, 0.15);
}

// A spherical drop with surface tension and no gravity is at rest (Young-Laplace). The currents the
// particles' bumpy surface drives are measured against the capillary speed sqrt(sigma / (rho R)).
TEST(Liquid, SphericalDropStaysNearRest) {
  const SceneFile scene = parse(R"({"version": 1, "name": "drop", "parameters": {"liquid.model": "flip",
    "liquid.spacing": 0.00125, "liquid.domain_min": [-0.02, -0.02, -0.02], "liquid.domain_max": [0.02, 0.02, 0.02],
    "liquid.surface_tension": 0.07, "fluid.gravity": [0, 0, 0], "fluid.ambient_density": 1.2, "time.dt": 0.002},
    "emitters": [{"type": "liquid_ball", "center": [0, 0, 0], "radius": 0.01}]})");
  World w;
  w.load(scene);
  while (w.stats().time < 0.3) w.step();
  double energy = 0.0, mass = 0.0;
  for (std::size_t i = 0; i < w.vortons().size(); ++i) {
    const double m = 1000.0 * w.vortons().volume[i];
    mass += m;
    energy += 0.5 * m * glm::dot(w.velocity()[i], w.velocity()[i]);
  }
  const double capillary = std::sqrt(0.07 / (1000.0 * 0.01));
  const double rms = std::sqrt(2 * energy / mass);
  std::printf(
      "drop at rest after %.2f s: rms speed %.2e m/s = %.2e of the capillary speed, max %.2e of it, "
      "volume %.4e m^3 (sphere %.4e)\n",
      w.stats().time, rms, rms / capillary, maxSpeed(w) / capillary, w.stats().liquidVolume,
      4.0 / 3.0 * std::numbers::pi * 1e-6);
  EXPECT_LE(rms / capillary, 0.05);
  EXPECT_NEAR(w.stats().liquidVolume / (4.0 / 3.0 * std::numbers::pi * 1e-6), 1.0, 0.02);
}

}  // namespace
}  // namespace eddy
