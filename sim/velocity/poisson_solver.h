// Placeholder until the poisson solver lands: behaves as the direct sum so the registry builds.
#pragma once
#include "sim/velocity/direct_solver.h"
namespace eddy {
class PoissonSolver final : public VelocitySolver {
 public:
  const char* name() const override { return "poisson"; }
  void computeVelocity(const Vortons& s, std::span<const glm::vec3> at, std::span<glm::vec3> u,
                       std::span<glm::mat3> g = {}) override {
    direct_.configure(options_);
    direct_.computeVelocity(s, at, u, g);
  }
 private:
  DirectSolver direct_;
};
}  // namespace eddy
