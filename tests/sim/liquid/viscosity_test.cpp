// The liquid's viscous step (sim/liquid/viscosity.h) against exact answers: the backward-Euler decay of a
// cellular flow at the discrete operator's rate, and no change to a rigid rotation of a drop with a free
// surface (it has no strain; a Laplacian viscosity would slow it at the surface).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sim/liquid/flip_solver.h"
#include "sim/liquid/viscosity.h"

namespace eddy {
namespace {

struct Faces {
  LiquidDomain d;
  std::vector<float> open[3], vel[3];
  std::vector<float> phi, cellOpen;
  explicit Faces(int n, float h) {
    d.min = glm::vec3(0.0f);
    d.h = h;
    d.nx = d.ny = d.nz = n;
    for (int a = 0; a < 3; ++a) {
      const std::size_t faces = std::size_t(n + 1) * std::size_t(n) * std::size_t(n);
      open[a].assign(faces, 1.0f);
      vel[a].assign(faces, 0.0f);
    }
    phi.assign(d.cells(), -1.0f);
    cellOpen.assign(d.cells(), 1.0f);
  }
  // Face of axis a at (i, j, k): position of its centre.
  std::size_t face(int a, int i, int j, int k) const {
    const std::size_t fx = std::size_t(d.nx + (a == 0)), fy = std::size_t(d.ny + (a == 1));
    return std::size_t(i) + fx * (std::size_t(j) + fy * std::size_t(k));
  }
  glm::vec3 centre(int a, int i, int j, int k) const {
    glm::vec3 x = d.h * (glm::vec3(float(i), float(j), float(k)) + glm::vec3(0.5f));
    x[a] -= 0.5f * d.h;
    return x;
  }
};

// The cellular flow u = sin(k x) cos(k y), v = -cos(k x) sin(k y), k = pi / L, in a box full of liquid: it is
// divergence-free on the staggered grid and free-slip walls leave it an eigenmode, so one backward-Euler
// step multiplies it by 1 / (1 + nu dt lambda), lambda = 2 (4 / h^2) sin^2(k h / 2).
TEST(Viscosity, CellularFlowDecaysAtTheDiscreteOperatorsRate) {
  const int n = 16;
  const float h = 0.01f, nuDt = 2e-5f;
  const double k = std::numbers::pi / double(n);  // per cell
  Faces f(n, h);
  for (int kk = 0; kk < n; ++kk)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= n; ++i) {
        f.vel[0][f.face(0, i, j, kk)] = float(std::sin(k * i) * std::cos(k * (j + 0.5)));
        f.vel[1][f.face(1, j, i, kk)] = float(-std::cos(k * (j + 0.5)) * std::sin(k * i));
      }
  const std::vector<float> u = f.vel[0], v = f.vel[1];
  ViscositySolver solver;
  const ViscositySolver::Result r = solver.solve(f.d, f.phi, f.cellOpen, f.open, f.vel, nuDt, 1e-7, 500);
  const double s = std::sin(0.5 * k);
  const double expected = 1.0 / (1.0 + double(nuDt) * 8.0 / (double(h) * h) * s * s);
  double worst = 0.0;
  for (std::size_t id = 0; id < u.size(); ++id) {
    worst = std::max(worst, std::abs(f.vel[0][id] - expected * u[id]));
    worst = std::max(worst, std::abs(f.vel[1][id] - expected * v[id]));
  }
  std::printf("cellular flow: factor %.6f expected, worst error %.2e, %d iterations\n", expected, worst,
              r.iterations);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(expected, 0.99);  // the step does something measurable
  for (float w : f.vel[2]) EXPECT_LT(std::abs(w), 1e-6f);
}

// No-slip walls: a box full of liquid moving along x at U, one backward-Euler step. Away from the x and z
// walls the step is the 1D problem (1 - nu dt d^2/dy^2) u = U with u = 0 on the floor and the ceiling, which
// the staggered grid's mirror images make (1 + 3 lambda) u_0 - lambda u_1 = U at the walls and
// (1 + 2 lambda) u_j - lambda (u_{j-1} + u_{j+1}) = U inside, lambda = nu dt / h^2: solved here directly.
TEST(Viscosity, NoSlipWallsGiveTheMirroredOneDimensionalProfile) {
  const int n = 16;
  const float h = 0.01f, lambda = 0.1f;
  Faces f(n, h);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 1; i < n; ++i) f.vel[0][f.face(0, i, j, k)] = 1.0f;
  ViscositySolver solver;
  solver.setNoSlip(true);
  const ViscositySolver::Result r =
      solver.solve(f.d, f.phi, f.cellOpen, f.open, f.vel, lambda * h * h, 1e-7, 500);
  // Thomas's algorithm for the tridiagonal 1D system.
  std::vector<double> diag(n, 1.0 + 2.0 * lambda), rhs(n, 1.0), u(n);
  diag[0] = diag[n - 1] = 1.0 + 3.0 * lambda;
  for (int j = 1; j < n; ++j) {
    const double m = -lambda / diag[j - 1];
    diag[j] -= m * -lambda;
    rhs[j] -= m * rhs[j - 1];
  }
  u[n - 1] = rhs[n - 1] / diag[n - 1];
  for (int j = n - 2; j >= 0; --j) u[j] = (rhs[j] + lambda * u[j + 1]) / diag[j];
  double worst = 0.0;
  for (int j = 0; j < n; ++j) worst = std::max(worst, std::abs(f.vel[0][f.face(0, n / 2, j, n / 2)] - u[j]));
  std::printf(
      "no-slip: u next to the floor %.5f (1D %.5f), mid-depth %.5f (1D %.5f), worst error %.2e, %d "
      "iterations\n",
      f.vel[0][f.face(0, n / 2, 0, n / 2)], u[0], f.vel[0][f.face(0, n / 2, n / 2, n / 2)], u[n / 2], worst,
      r.iterations);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(u[0], 0.9);  // the wall holds the first layer back
}

// A ball of liquid in rigid rotation about z, with air (a void) around it: the strain is zero, so the
// viscous step changes nothing, at any viscosity, at the free surface too.
TEST(Viscosity, RigidRotationOfADropIsUnchanged) {
  const int n = 24;
  const float h = 0.01f, R = 0.07f, omega = 3.0f;
  Faces f(n, h);
  const glm::vec3 c(0.5f * float(n) * h);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        f.phi[std::size_t(i) + std::size_t(n) * (std::size_t(j) + std::size_t(n) * std::size_t(k))] =
            glm::length(h * (glm::vec3(float(i), float(j), float(k)) + glm::vec3(0.5f)) - c) - R;
  for (int a = 0; a < 2; ++a)
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n + (a == 1); ++j)
        for (int i = 0; i < n + (a == 0); ++i) {
          const glm::vec3 x = f.centre(a, i, j, k) - c;
          f.vel[a][f.face(a, i, j, k)] = a == 0 ? -omega * x.y : omega * x.x;
        }
  const std::vector<float> u = f.vel[0], v = f.vel[1];
  ViscositySolver solver;
  solver.solve(f.d, f.phi, f.cellOpen, f.open, f.vel, 1e-2f, 1e-7, 500);
  // Off the walls (the step takes the walls' normal velocity as zero).
  float worst = 0.0f;
  for (int k = 0; k < n; ++k)
    for (int j = 1; j < n; ++j)
      for (int i = 1; i < n; ++i) {
        const std::size_t fu = f.face(0, i, j, k), fv = f.face(1, i, j, k);
        worst = std::max({worst, std::abs(f.vel[0][fu] - u[fu]), std::abs(f.vel[1][fv] - v[fv])});
      }
  std::printf("rigid rotation: largest change %.2e m/s (surface speed %.2f m/s)\n", worst, omega * R);
  EXPECT_LT(worst, 1e-5f * omega * R);
}

}  // namespace
}  // namespace eddy
