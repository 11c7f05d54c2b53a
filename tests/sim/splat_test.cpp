#include <gtest/gtest.h>

#include "engine/parallel.h"
#include "sim/density_splat.h"
#include "sim/emitters.h"

namespace eddy {
namespace {

double sum(const UniformGrid<float>& g) {
  double s = 0.0;
  for (float v : g.values()) s += v;
  return s * double(g.spacing()) * g.spacing() * g.spacing();
}

TEST(DensitySplat, ConservesMassOnAFittedGrid) {
  DensityBall b;
  b.radius = 0.2f;
  b.spacing = 0.02f;
  b.densityExcess = 5.0f;
  b.jitter = 0.3f;
  Vortons v;
  emit(b, v, 11);
  double mass = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) mass += double(v.densityExcess[i]) * v.volume[i];
  GridFit fit;
  fit.spacing = 0.013f;
  UniformGrid<float> grid(fitGrid(v, 2.0f, fit));
  DensitySplatter s;
  s.splat(v, 2.0f, grid);
  EXPECT_NEAR(sum(grid), mass, 1e-5 * mass);
}

TEST(DensitySplat, ConservesMassWhenAFixedGridClipsTheSupport) {
  Vortons v;
  v.add(glm::vec3(0.0f), glm::vec3(0.0f), 0.1f, 1e-3f, 3.0f);  // support sticks out of the grid
  v.add(glm::vec3(5.0f), glm::vec3(0.0f), 0.1f, 2e-3f, 1.0f);  // entirely outside: clamped onto it
  GridGeometry g;
  g.shape = {10, 10, 10};
  g.spacing = 0.05f;
  g.origin = glm::vec3(-0.02f);
  UniformGrid<float> grid(g);
  DensitySplatter s;
  s.splat(v, 2.0f, grid);
  EXPECT_NEAR(sum(grid), 3e-3 + 2e-3, 1e-8);
}

TEST(DensitySplat, UniformLatticeSplatsToAFlatInterior) {
  DensityBall b;
  b.radius = 0.3f;
  b.spacing = 0.03f;
  b.densityExcess = 1.0f;
  Vortons v;
  emit(b, v);
  GridFit fit;
  fit.spacing = 0.015f;
  UniformGrid<float> grid(fitGrid(v, 2.0f, fit));
  DensitySplatter s;
  s.splat(v, 2.0f, grid);
  // The cubic B-spline of support 2 spacings is a partition of unity on the lattice: the interior is flat.
  for (float r : {0.0f, 0.05f, 0.1f}) {
    EXPECT_NEAR(grid.sample(glm::vec3(r, -r, 0.5f * r)), 1.0f, 1e-3f) << r;
  }
  EXPECT_NEAR(grid.sample(glm::vec3(0.45f, 0, 0)), 0.0f, 1e-6f);
}

TEST(DensitySplat, BitwiseIdenticalForOneAndTwoThreads) {
  DensityBall b;
  b.radius = 0.2f;
  b.spacing = 0.02f;
  b.jitter = 0.4f;
  Vortons v;
  emit(b, v, 5);
  GridFit fit;
  fit.spacing = 0.01f;
  UniformGrid<float> a(fitGrid(v, 2.0f, fit)), c(fitGrid(v, 2.0f, fit));
  DensitySplatter s;
  parallel::setThreadCount(1);
  s.splat(v, 2.0f, a);
  parallel::setThreadCount(2);
  s.splat(v, 2.0f, c);
  parallel::setThreadCount(0);
  EXPECT_EQ(a.values(), c.values());
}

TEST(DensitySplat, FitGridRefusesHugeGrids) {
  Vortons v;
  v.add(glm::vec3(0.0f), glm::vec3(0.0f), 0.01f, 1e-6f, 1.0f);
  v.add(glm::vec3(100.0f), glm::vec3(0.0f), 0.01f, 1e-6f, 1.0f);
  GridFit fit;
  fit.spacing = 0.01f;
  fit.maxPoints = 1u << 20;
  EXPECT_THROW(fitGrid(v, 2.0f, fit), std::exception);
}

}  // namespace
}  // namespace eddy
