#include <random>

#include <gtest/gtest.h>

#include "engine/uniform_grid.h"

namespace eddy {
namespace {

GridGeometry geometry(int nx, int ny, int nz, float h = 0.5f, glm::vec3 origin = {-1.0f, 2.0f, 0.25f}) {
  GridGeometry g;
  g.shape = {nx, ny, nz};
  g.spacing = h;
  g.origin = origin;
  return g;
}

TEST(UniformGrid, IndexIsXFastestAndPositionsFollowOriginAndSpacing) {
  UniformGrid<float> grid(geometry(4, 3, 2));
  EXPECT_EQ(grid.size(), 24u);
  EXPECT_EQ(grid.index(0, 0, 0), 0u);
  EXPECT_EQ(grid.index(1, 0, 0), 1u);
  EXPECT_EQ(grid.index(0, 1, 0), 4u);
  EXPECT_EQ(grid.index(0, 0, 1), 12u);
  EXPECT_EQ(grid.index(3, 2, 1), 23u);
  const glm::vec3 p = grid.position(3, 2, 1);
  EXPECT_FLOAT_EQ(p.x, -1.0f + 1.5f);
  EXPECT_FLOAT_EQ(p.y, 2.0f + 1.0f);
  EXPECT_FLOAT_EQ(p.z, 0.25f + 0.5f);
}

TEST(UniformGrid, TrilinearSampleOfALinearFieldIsExact) {
  UniformGrid<float> grid(geometry(6, 5, 7));
  auto f = [](glm::vec3 p) { return 1.5f + 2.0f * p.x - 0.75f * p.y + 0.5f * p.z; };
  for (int k = 0; k < grid.nz(); ++k)
    for (int j = 0; j < grid.ny(); ++j)
      for (int i = 0; i < grid.nx(); ++i) grid.at(i, j, k) = f(grid.position(i, j, k));
  std::mt19937 rng(7);
  const glm::vec3 lo = grid.origin(), hi = grid.geometry().extentMax();
  for (int n = 0; n < 200; ++n) {
    glm::vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<float>(lo[a], hi[a])(rng);
    EXPECT_NEAR(grid.sample(p), f(p), 1e-4f);
    // The central-difference gradient of a linear field is its exact gradient, everywhere.
    const glm::vec3 g = grid.gradient(p);
    EXPECT_NEAR(g.x, 2.0f, 1e-3f);
    EXPECT_NEAR(g.y, -0.75f, 1e-3f);
    EXPECT_NEAR(g.z, 0.5f, 1e-3f);
  }
}

TEST(UniformGrid, SampleClampsOutsideAndSurvivesNaN) {
  UniformGrid<float> grid(geometry(3, 3, 3), 2.0f);
  grid.at(0, 0, 0) = 5.0f;
  EXPECT_FLOAT_EQ(grid.sample(grid.origin() - glm::vec3(10.0f)), 5.0f);
  EXPECT_FLOAT_EQ(grid.sample(glm::vec3(NAN)), 5.0f);
  EXPECT_FLOAT_EQ(grid.sample(grid.geometry().extentMax() + glm::vec3(3.0f)), 2.0f);
}

TEST(UniformGrid, SplatConservesMassAndIsTheTransposeOfSample) {
  UniformGrid<double> grid(geometry(8, 8, 8));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2.0f, 6.0f);  // some points fall outside the lattice
  double total = 0.0;
  for (int n = 0; n < 500; ++n) {
    const glm::vec3 p(u(rng), u(rng) + 2.0f, u(rng));
    const double m = 0.5 + 0.001 * n;
    grid.splat(p, m);
    total += m;
  }
  double sum = 0.0;
  for (double v : grid.values()) sum += v;
  EXPECT_NEAR(sum, total, 1e-9 * total);

  // <splat(p), f> == sample(f, p) for a random field f: splat is the adjoint of sampling.
  UniformGrid<double> f(geometry(8, 8, 8)), s(geometry(8, 8, 8));
  for (auto& v : f.values()) v = std::uniform_real_distribution<double>(0, 1)(rng);
  const glm::vec3 p(0.3f, 3.1f, 1.7f);
  s.splat(p, 1.0);
  double dot = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) dot += f[i] * s[i];
  EXPECT_NEAR(dot, f.sample(p), 1e-6);
}

TEST(UniformGrid, GradientAtLatticePointsIsCentralDifference) {
  UniformGrid<float> grid(geometry(5, 5, 5, 0.1f, glm::vec3(0.0f)));
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        const glm::vec3 p = grid.position(i, j, k);
        grid.at(i, j, k) = p.x * p.x + p.y * p.z;
      }
  // Central differences are exact for quadratics at interior points.
  const glm::vec3 g = grid.gradientAt(2, 1, 3);
  const glm::vec3 p = grid.position(2, 1, 3);
  EXPECT_NEAR(g.x, 2.0f * p.x, 1e-4f);
  EXPECT_NEAR(g.y, p.z, 1e-4f);
  EXPECT_NEAR(g.z, p.y, 1e-4f);
}

}  // namespace
}  // namespace eddy
