// Direct Biot-Savart summation, O(N M) for N sources and M targets, with the selected regularized core
// (options().core; see kernels.h):
//   u(x) = 1/(4 pi) sum_j (omega_j V_j) x r K(|r|^2, delta_j^2),   r = x - x_j, delta_j = radius_j,
// finite everywhere, tending to the singular Biot-Savart law far from the cores, with the analytic gradient.
// Sources are packed into structure-of-arrays float buffers so the inner loop vectorizes (AVX2/FMA clone
// chosen at run time); targets are split across threads; every target's sum runs in source order, so results
// do not depend on the thread count. Cost per pair, one core of the dev machine
// (docs/benchmarks-velocity.md): Rosenhead-Moore ~3e9 pairs/s velocity, 1e9 with gradient; Gaussian 0.66e9
// and 0.39e9. Radii below 1e-6 m are treated as 1e-6 m (kernels::kMinDelta2) so coincident vortons give
// finite values.
#pragma once

#include "sim/velocity/kernels.h"
#include "sim/velocity/velocity_solver.h"

namespace eddy {

class DirectSolver final : public VelocitySolver {
 public:
  const char* name() const override { return "direct"; }
  void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                       std::span<glm::mat3> gradient = {}) override;

 private:
  kernels::SourceBuffers packed_;  // reused between calls
};

}  // namespace eddy
