// poisson (vortex-in-cell): velocity from vorticity through a grid, with free-space (open) boundaries.
//
// Promise: for sources with (roughly) one core radius delta, computeVelocity returns the velocity of the same
// Rosenhead-Moore-regularized Biot-Savart law as `direct`,
//   u(x) = 1/(4 pi) sum_j (omega_j V_j) x r / (|r|^2 + delta^2)^(3/2),
// to within about 1e-2 relative RMS at the default settings (m/s; gradient in 1/s, column b = du/dx_b).
//
// Method (Hockney-Eastwood), and why:
//  1. Splat strengths s_j = omega_j V_j onto a lattice of spacing h with the M6' kernel (interpolating,
//     reproduces quartics, 6 points per axis; M4' via setStencil(4)). Gather-style by z-planes, so the sum
//     at every point runs in a fixed order: results do not depend on the thread count.
//  2. Convolve with the *analytic gradient of the smoothed Green's function*, dG/dx_b with
//     G = 1 / (4 pi sqrt(r^2 + delta^2)) (the stream function of one Rosenhead-Moore vorton), by FFT on a
//     domain doubled in every axis, which makes the circular convolution equal the open-boundary one
//     exactly. u = curl A = sum_b grad_b G x s is formed in Fourier space: 3 forward real FFTs, a pointwise
//     cross product with the 3 kernel spectra (purely imaginary, the kernels being odd), 3 inverse FFTs.
//     Convolving with grad G rather than solving for A and differencing it leaves no finite-difference error
//     in u, and using the same regularized G as `direct` removes the core/grid-smoothing mismatch: what is
//     left is the lattice's representation of a kernel whose scale is delta (aliasing of the near field,
//     which interpolation order barely helps), hence h must be a fraction of delta.
//  3. Interpolate u back to the targets with the same weights; the gradient is the derivative of that
//     interpolant (a finite-difference stencil on the grid).
// FFT rather than multigrid: the open boundary is exact (no treecode boundary values), the cost is a fixed
// O(M log M), and a self-sorting mixed-radix (2, 3, 4, 5) FFT is compact; FFTW is not a dependency.
//
// Grid: h = options.gridSpacing, or kAutoSpacing * delta when that is 0 (delta = the strength-weighted mean
// core radius; h/delta = 0.4 is what keeps random, uncorrelated vorticity within 1e-2; smooth fields such as
// a ring reach 1e-2 near h = delta), coarsened automatically until the padded grid fits 2^26 points; it
// covers every source and target plus max(gridPadding, stencil / 2 + 1) cells, each dimension rounded up to a
// 2^a 3^b 5^c size. Vortons whose radius differs from delta are treated as if they had radius delta. Refuses
// (InputError naming velocity.grid_spacing) a set spacing whose padded FFT grid exceeds 2^26 points. Cost:
// O(N + M + G log G) for N sources, M targets and G grid points; memory about 20 bytes per padded grid point
// (1.3 GB at the cap). Buffers, FFT plans and kernel spectra are kept between calls and rebuilt only when the
// grid size, spacing or delta change.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/velocity/velocity_solver.h"

namespace eddy {

struct PoissonFft;  // poisson_solver.cpp

class PoissonSolver final : public VelocitySolver {
 public:
  PoissonSolver();
  ~PoissonSolver() override;
  const char* name() const override { return "poisson"; }
  void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                       std::span<glm::mat3> gradient = {}) override;

  // Layout of the last solve (for tests and benchmarks): lattice points per axis, spacing (m), delta (m).
  int gridNx() const { return n_[0]; }
  int gridNy() const { return n_[1]; }
  int gridNz() const { return n_[2]; }
  float gridSpacing() const { return h_; }
  float coreRadius() const { return delta_; }
  // Wall-clock milliseconds of the last call's stages (kernel = rebuilding the kernel spectra, 0 when
  // reused).
  struct Timings {
    double kernel = 0, splat = 0, fft = 0, interpolate = 0;
  };
  const Timings& timings() const { return timings_; }

  // Splat/interpolation stencil: 6 (M6', default) or 4 (M4') points per axis.
  void setStencil(int points) { points_ = points == 4 ? 4 : 6; }
  int stencil() const { return points_; }

  static constexpr double kAutoSpacing = 0.4;  // h = kAutoSpacing * delta when options.gridSpacing is 0
  static constexpr std::size_t kMaxPaddedPoints = std::size_t(1) << 26;
  // Lowers the cap on padded points (tests use it to exercise the guard cheaply); clamped to
  // kMaxPaddedPoints.
  void setMaxPaddedPoints(std::size_t points) { maxPadded_ = std::min(points, kMaxPaddedPoints); }

 private:
  void prepare(int nx, int ny, int nz, float h, float delta);
  template <class Kernel>
  void splat(const Vortons& s);
  void solve();
  template <class Kernel>
  void interpolate(std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                   std::span<glm::mat3> gradient) const;

  std::unique_ptr<PoissonFft> fft_;  // FFT plans and per-thread scratch
  Timings timings_;
  int points_ = 6;
  std::size_t maxPadded_ = kMaxPaddedPoints;
  int n_[3] = {0, 0, 0};  // lattice points per axis (the padded FFT grid is twice this)
  float h_ = 0.0f, delta_ = 0.0f;
  float kernelH_ = -1.0f, kernelDelta_ = -1.0f;
  glm::vec3 origin_{0.0f};
  // Real grids, n_[0] x n_[1] x n_[2], x fastest: strengths on input, velocity components on output.
  std::vector<float> grid_[3];
  // Half spectrum (n_[0] + 1) x 2 n_[1] x 2 n_[2], split real/imaginary, one per component, and the kernel
  // spectra's imaginary parts (already divided by the FFT normalization).
  std::vector<float> re_[3], im_[3], kernel_[3];
  // Splat bookkeeping: vortons counting-sorted by their base z cell.
  std::vector<std::uint32_t> order_, bucketStart_;
  std::vector<int> bucket_;
  std::vector<glm::vec3> packedQ_, packedS_;  // lattice coordinates, strengths omega V, in bucket order
};

}  // namespace eddy
