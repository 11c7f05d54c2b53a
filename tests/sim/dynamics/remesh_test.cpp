// Remeshing with M4' and Lambda_{4,2}: conservation of total strength and of its first and second moments
// (exact for a kernel reproducing quadratics; Lambda_{4,2} the third too), identity on particles already on
// the lattice, the damping of a barely resolved lattice mode, the threshold's bookkeeping, and determinism
// across threads and layouts.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "engine/parallel.h"
#include "engine/lambda42.h"
#include "engine/m4prime.h"
#include "sim/dynamics/remesh.h"

namespace eddy {
namespace {

Vortons randomBall(std::size_t n, std::uint32_t seed, glm::vec3 centre = glm::vec3(0.3f, -0.2f, 0.1f)) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Vortons v;
  while (v.size() < n) {
    const glm::vec3 p(u(rng), u(rng), u(rng));
    if (glm::dot(p, p) > 1.0f) continue;
    v.add(centre + p, {u(rng), u(rng), 2.0f + u(rng)}, 0.05f, 1e-4f * (1.5f + u(rng)), 1.0f + 0.5f * u(rng));
    v.temperature.back() = 3.0f * u(rng);
    v.fuel.back() = 0.5f + 0.5f * u(rng);
  }
  return v;
}

// Zeroth, first and second moments of omega V (per component of omega) and of the scalars' contents.
struct Moments {
  double m0[6]{}, m1[6][3]{}, m2[6][6]{};  // field f: omega x, y, z, rho, T, fuel; m2 over (a <= b) pairs
  double scale[6]{};                       // sum |content| for tolerances
};

Moments moments(const Vortons& v) {
  Moments m;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double V = v.volume[i];
    const double c[6] = {v.vorticity[i].x * V,   v.vorticity[i].y * V, v.vorticity[i].z * V,
                         v.densityExcess[i] * V, v.temperature[i] * V, v.fuel[i] * V};
    const glm::dvec3 x(v.position[i]);
    for (int f = 0; f < 6; ++f) {
      m.m0[f] += c[f];
      m.scale[f] += std::abs(c[f]);
      int p = 0;
      for (int a = 0; a < 3; ++a) {
        m.m1[f][a] += c[f] * x[a];
        for (int b = a; b < 3; ++b) m.m2[f][p++] += c[f] * x[a] * x[b];
      }
    }
  }
  return m;
}

void expectConserved(const Moments& a, const Moments& b, double rel) {
  for (int f = 0; f < 6; ++f) {
    const double s = a.scale[f];  // positions are O(1) m, so moments share the content's scale
    EXPECT_NEAR(b.m0[f], a.m0[f], rel * s) << "field " << f;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(b.m1[f][k], a.m1[f][k], rel * s) << "field " << f << " axis " << k;
    for (int k = 0; k < 6; ++k)
      EXPECT_NEAR(b.m2[f][k], a.m2[f][k], rel * s) << "field " << f << " pair " << k;
  }
}

class RemeshKernels : public ::testing::TestWithParam<RemeshKernel> {};

const char* kernelName(RemeshKernel k) {
  return k == RemeshKernel::Lambda42 ? "lambda42" : "m4prime";
}

// Third moments of the omega V components, sum c x_a x_b x_c (a <= b <= c), and sum |c| |x|^3.
void thirdMoments(const Vortons& v, double m3[3][10], double scale[3]) {
  for (int f = 0; f < 3; ++f) {
    scale[f] = 0.0;
    for (int k = 0; k < 10; ++k) m3[f][k] = 0.0;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    const glm::dvec3 x(v.position[i]);
    for (int f = 0; f < 3; ++f) {
      const double c = double(v.vorticity[i][f]) * v.volume[i];
      scale[f] += std::abs(c) * std::pow(glm::length(x), 3.0);
      int p = 0;
      for (int a = 0; a < 3; ++a)
        for (int b = a; b < 3; ++b)
          for (int d = b; d < 3; ++d) m3[f][p++] += c * x[a] * x[b] * x[d];
    }
  }
}

TEST_P(RemeshKernels, ConservesStrengthAndFirstAndSecondMoments) {
  const Vortons in = randomBall(4000, 1);
  Remesher r;
  Vortons out;
  const RemeshStats st = r.remesh(in,
                                  {.spacing = 0.07f,
                                   .origin = glm::vec3(0.01f),
                                   .dropThreshold = 0.0f,
                                   .clipScalars = false,
                                   .kernel = GetParam()},
                                  out);
  EXPECT_EQ(st.input, in.size());
  EXPECT_GT(st.kept, in.size() / 2);
  const Moments a = moments(in), b = moments(out);
  double worst = 0.0;
  for (int f = 0; f < 6; ++f) {
    worst = std::max(worst, std::abs(b.m0[f] - a.m0[f]) / a.scale[f]);
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(b.m1[f][k] - a.m1[f][k]) / a.scale[f]);
    for (int k = 0; k < 6; ++k) worst = std::max(worst, std::abs(b.m2[f][k] - a.m2[f][k]) / a.scale[f]);
  }
  // The third moments: Lambda_{4,2} reproduces cubics, M4' does not.
  double a3[3][10], b3[3][10], s3[3], t3[3], worst3 = 0.0;
  thirdMoments(in, a3, s3);
  thirdMoments(out, b3, t3);
  for (int f = 0; f < 3; ++f)
    for (int k = 0; k < 10; ++k) worst3 = std::max(worst3, std::abs(b3[f][k] - a3[f][k]) / s3[f]);
  std::printf("%s: remesh %zu -> %zu (%zu nodes): worst moment error / sum|content| = %.3g, third %.3g\n",
              kernelName(GetParam()), st.input, st.kept, st.nodes, worst, worst3);
  expectConserved(a, b, 2e-7);
  if (GetParam() == RemeshKernel::Lambda42)
    EXPECT_LT(worst3, 1e-7);  // measured 1.2e-8 (the round-off of float positions)
  else
    EXPECT_GT(worst3, 3e-7);  // measured 8e-7
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_EQ(out.radius[i], 0.07f);
    ASSERT_FLOAT_EQ(out.volume[i], 0.07f * 0.07f * 0.07f);
  }
}

// A lattice mode omega_z = cos(k x) carried by particles half a spacing off the nodes: the remeshed nodes
// carry G cos(k x_node), with G = sum_j W(j - 1/2) cos(k h (j - 1/2)) (the kernel's symbol at that offset).
// At k h = pi / 4 (eight spacings a wavelength, the scale of a vortex core two spacings wide) M4' loses 1 - G
// = 8.5e-3 of the amplitude per remesh and Lambda_{4,2} 1.0e-3; at k h = pi / 2 11.6 % and 5.0 %.
TEST_P(RemeshKernels, DampsABarelyResolvedModeByTheKernelsSymbol) {
  const float h = 0.125f;
  for (const int wavelength : {8, 4}) {
    const double k = 2.0 * std::numbers::pi / (wavelength * h);
    Vortons in;
    const int n = 4 * wavelength;  // whole wavelengths along x, periodic content away from the ends
    for (int i = 0; i < n; ++i) {  // one row along x: y and z sit on the nodes, where the kernel is 1
      const float x = (float(i) + 0.5f) * h;
      in.add(glm::vec3(x, 0.0f, 0.0f), {0.0f, 0.0f, float(std::cos(k * x))}, h, h * h * h);
    }
    Remesher r;
    Vortons out;
    r.remesh(in, {.spacing = h, .origin = glm::vec3(0.0f), .dropThreshold = 0.0f, .kernel = GetParam()}, out);
    // Least-squares amplitude over the nodes of the row a full kernel support away from its ends.
    double num = 0.0, den = 0.0;
    for (std::size_t q = 0; q < out.size(); ++q) {
      const glm::vec3 p = out.position[q];
      if (p.y != 0.0f || p.z != 0.0f) continue;
      if (p.x < 4 * h || p.x > (n - 4) * h) continue;
      const double c = std::cos(k * p.x);
      num += out.vorticity[q].z * c;
      den += c * c;
    }
    const double G = num / den;
    double symbol = 0.0;
    for (int j = -3; j <= 3; ++j) {
      const double u = j - 0.5;
      symbol += (GetParam() == RemeshKernel::Lambda42 ? lambda42(u) : m4prime(u)) * std::cos(k * h * u);
    }
    std::printf("%s: k h = pi/%d: amplitude after one remesh %.6f (symbol %.6f)\n", kernelName(GetParam()),
                wavelength / 2, G, symbol);
    EXPECT_NEAR(G, symbol, 1e-5);
    const double loss = 1.0 - G;
    if (GetParam() == RemeshKernel::Lambda42)
      EXPECT_LT(loss, wavelength == 8 ? 1.5e-3 : 0.06);
    else
      EXPECT_GT(loss, wavelength == 8 ? 7e-3 : 0.1);
  }
}

TEST(Remesh, ThresholdDropsOnlyWhatItReports) {
  const Vortons in = randomBall(3000, 2);
  Remesher r;
  Vortons out;
  const RemeshStats st =
      r.remesh(in, {.spacing = 0.06f, .origin = glm::vec3(0.0f), .dropThreshold = 0.05f}, out);
  EXPECT_LT(st.kept, st.nodes);
  const Moments a = moments(in), b = moments(out);
  std::printf(
      "threshold 0.05: kept %zu of %zu nodes, dropped strength (%.3g %.3g %.3g) of (%.3g %.3g %.3g)\n",
      st.kept, st.nodes, st.droppedStrength.x, st.droppedStrength.y, st.droppedStrength.z, a.m0[0], a.m0[1],
      a.m0[2]);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.m0[c] + st.droppedStrength[c], a.m0[c], 2e-7 * a.scale[c]);
  EXPECT_NEAR(b.m0[3] + st.droppedDensity, a.m0[3], 2e-7 * a.scale[3]);
}

TEST_P(RemeshKernels, ParticlesOnTheLatticeAreUnchanged) {
  // Both kernels interpolate: W(0) = 1 and W(nonzero integer) = 0, so lattice particles map to themselves.
  Vortons in;
  const float h = 0.125f;  // exact in binary, so positions are exactly on nodes
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 3; ++i)
        in.add(glm::vec3(float(i), float(j), float(k)) * h,
               {float(i + 1), float(j - 2), float(k) * 0.5f + 0.1f}, h, h * h * h, float(i + j + k) + 1.0f);
  Remesher r;
  Vortons out;
  r.remesh(in, {.spacing = h, .origin = glm::vec3(0.0f), .dropThreshold = 1e-6f, .kernel = GetParam()}, out);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {  // both in (z, y, x) lattice order
    EXPECT_EQ(out.position[i], in.position[i]);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(out.vorticity[i][a], in.vorticity[i][a], 1e-6f);
    EXPECT_NEAR(out.densityExcess[i], in.densityExcess[i], 1e-6f);
  }
}

bool sameVortons(const Vortons& a, const Vortons& b) {
  auto eq = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return eq(a.position, b.position) && eq(a.vorticity, b.vorticity) && eq(a.radius, b.radius) &&
         eq(a.volume, b.volume) && eq(a.densityExcess, b.densityExcess) && eq(a.temperature, b.temperature) &&
         eq(a.fuel, b.fuel);
}

TEST_P(RemeshKernels, DeterministicAcrossThreadsAndLayouts) {
  const Vortons in = randomBall(20000, 3);
  const RemeshSettings s{
      .spacing = 0.05f, .origin = glm::vec3(0.0f), .dropThreshold = 1e-4f, .kernel = GetParam()};
  Vortons out[3];
  for (int t = 1; t <= 2; ++t) {
    parallel::setThreadCount(t);
    Remesher r;
    r.remesh(in, s, out[t - 1]);
  }
  parallel::setThreadCount(0);
  Remesher sparse;
  sparse.setMaxDenseCells(1);  // the hashed cell list and the sorted node list
  sparse.remesh(in, s, out[2]);
  EXPECT_GT(out[0].size(), 0u);
  EXPECT_TRUE(sameVortons(out[0], out[1]));
  EXPECT_TRUE(sameVortons(out[0], out[2]));
}

TEST_P(RemeshKernels, FarApartCloudsAndEmptyInput) {
  Vortons in = randomBall(500, 4);
  const Vortons far = randomBall(500, 5, glm::vec3(2e4f, 0.0f, -1e4f));
  for (std::size_t i = 0; i < far.size(); ++i) {
    in.add(far.position[i], far.vorticity[i], far.radius[i], far.volume[i], far.densityExcess[i]);
    in.temperature.back() = far.temperature[i];
    in.fuel.back() = far.fuel[i];
  }
  Remesher r;
  Vortons out;
  const RemeshStats st = r.remesh(in,
                                  {.spacing = 0.1f,
                                   .origin = glm::vec3(0.0f),
                                   .dropThreshold = 0.0f,
                                   .clipScalars = false,
                                   .kernel = GetParam()},
                                  out);
  EXPECT_LT(st.nodes, (GetParam() == RemeshKernel::Lambda42 ? 216 : 64) * in.size());
  const Moments a = moments(in), b = moments(out);
  for (int f = 0; f < 6; ++f) EXPECT_NEAR(b.m0[f], a.m0[f], 2e-7 * a.scale[f]);
  Vortons empty, none;
  EXPECT_EQ(r.remesh(empty, {.spacing = 0.1f, .kernel = GetParam()}, none).kept, 0u);
  EXPECT_TRUE(none.empty());
}

INSTANTIATE_TEST_SUITE_P(Remesh, RemeshKernels,
                         ::testing::Values(RemeshKernel::M4Prime, RemeshKernel::Lambda42),
                         [](const ::testing::TestParamInfo<RemeshKernel>& i) {
                           return std::string(kernelName(i.param));
                         });

}  // namespace
}  // namespace eddy

namespace eddy {
namespace {

TEST(Remesh, RestoreMomentsGivesBackDroppedStrengthImpulseAndMass) {
  const Vortons in = randomBall(3000, 4);
  Remesher r;
  Vortons out;
  r.remesh(in, {.spacing = 0.06f, .origin = glm::vec3(0.0f), .dropThreshold = 0.05f}, out);
  const StrengthMoments a = strengthMoments(in), dropped = strengthMoments(out);
  ASSERT_GT(glm::length(dropped.impulse - a.impulse), 1e-4 * glm::length(a.impulse));  // the drop changed it
  restoreMoments(out, a);
  const StrengthMoments b = strengthMoments(out);
  std::printf("restore: impulse error %.3g -> %.3g, mass error %.3g -> %.3g (relative)\n",
              glm::length(dropped.impulse - a.impulse) / glm::length(a.impulse),
              glm::length(b.impulse - a.impulse) / glm::length(a.impulse),
              std::abs(dropped.mass - a.mass) / a.mass, std::abs(b.mass - a.mass) / a.mass);
  EXPECT_LT(glm::length(b.strength - a.strength), 1e-5 * glm::length(a.strength));
  EXPECT_LT(glm::length(b.impulse - a.impulse), 1e-5 * glm::length(a.impulse));
  EXPECT_NEAR(b.mass, a.mass, 1e-5 * std::abs(a.mass));
}

TEST(Remesh, MakesNoNewExtremaOfTheThermalScalarsAndRestoresTheirContent) {
  // A hot ball with a sharp edge: M4' alone overshoots there (above the ball's temperature, below zero).
  Vortons in;
  const float h = 0.02f;
  for (int k = -12; k <= 12; ++k)
    for (int j = -12; j <= 12; ++j)
      for (int i = -12; i <= 12; ++i) {
        const glm::vec3 x = h * glm::vec3(float(i) + 0.37f, float(j) + 0.21f, float(k) + 0.43f);
        in.add(x, glm::vec3(0.0f, 0.0f, 1.0f), h, h * h * h);
        const bool inside = glm::length(x) < 0.15f;
        in.temperature.back() = inside ? 50.0 : 0.0;
        in.fuel.back() = inside ? 0.05 : 0.0;
        in.smoke.back() = inside ? 0.2 : 0.0;
      }
  auto range = [](const std::vector<double>& q) {
    const auto [lo, hi] = std::minmax_element(q.begin(), q.end());
    return std::pair<double, double>(*lo, *hi);
  };
  Remesher r;
  Vortons raw, clipped;
  r.remesh(in, {.spacing = h, .origin = glm::vec3(0.0f), .dropThreshold = 0.0f, .clipScalars = false}, raw);
  ASSERT_GT(range(raw.temperature).second, 50.0 * (1.0 + 1e-3));  // the overshoot this guards against
  ASSERT_LT(range(raw.temperature).first, -1e-3);
  const StrengthMoments before = strengthMoments(in);
  r.remesh(in, {.spacing = h, .origin = glm::vec3(0.0f), .dropThreshold = 1e-4f}, clipped);
  restoreMoments(clipped, before);
  for (auto [q, top] : {std::pair{&clipped.temperature, 50.0}, std::pair{&clipped.fuel, 0.05},
                        std::pair{&clipped.smoke, 0.2}}) {
    const auto [lo, hi] = range(*q);
    std::printf("clipped and restored: range [%.3g, %.6g] of [0, %g]\n", lo, hi, top);
    EXPECT_GE(lo, 0.0);
    // The restored content is shared in proportion to |q|: at most the clipped fraction above the top.
    EXPECT_LE(hi, top * (1.0 + 1e-2));
  }
  const StrengthMoments after = strengthMoments(clipped);
  EXPECT_NEAR(after.heat / before.heat, 1.0, 1e-12);
  EXPECT_NEAR(after.fuel / before.fuel, 1.0, 1e-12);
  EXPECT_NEAR(after.smoke / before.smoke, 1.0, 1e-12);
}

TEST(Remesh, CarriesTheAgeOfTheParticles) {
  Vortons in = randomBall(2000, 5);
  for (float& a : in.age) a = 2.5f;
  Remesher r;
  Vortons out;
  r.remesh(in, {.spacing = 0.07f, .origin = glm::vec3(0.0f), .dropThreshold = 0.0f}, out);
  ASSERT_FALSE(out.empty());
  for (float a : out.age) ASSERT_NEAR(a, 2.5f, 1e-4f);
}

}  // namespace
}  // namespace eddy
