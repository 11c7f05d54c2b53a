// Direct Biot-Savart summation, O(N M) for N sources and M targets, with the Rosenhead-Moore (low-order
// algebraic) regularized kernel:
//   u(x) = 1/(4 pi) sum_j (omega_j V_j) x r / (|r|^2 + delta_j^2)^(3/2),   r = x - x_j, delta_j = radius_j,
// which is finite everywhere, tends to the singular Biot-Savart law far from the core and has an analytic
// gradient. Sources are packed into structure-of-arrays float buffers so the inner loop vectorizes; targets
// are split across threads; every target's sum runs in source order, so results do not depend on threads.
#pragma once

#include <vector>

#include "sim/velocity/velocity_solver.h"

namespace eddy {

class DirectSolver final : public VelocitySolver {
 public:
  const char* name() const override { return "direct"; }
  void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                       std::span<glm::mat3> gradient = {}) override;

 private:
  // Packed sources: position, strength omega V / (4 pi), delta^2. Reused between calls.
  std::vector<float> x_, y_, z_, sx_, sy_, sz_, d2_;
};

}  // namespace eddy
