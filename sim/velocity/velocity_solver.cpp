#include "sim/velocity/velocity_solver.h"

#include "engine/error.h"
#include "sim/velocity/direct_solver.h"
#include "sim/velocity/poisson_solver.h"
#include "sim/velocity/treecode_solver.h"

namespace eddy {

std::vector<std::string> coreNames() {
  return {"rosenhead_moore", "gaussian"};
}

CoreKind parseCore(const std::string& name) {
  if (name == "rosenhead_moore") return CoreKind::RosenheadMoore;
  if (name == "gaussian") return CoreKind::Gaussian;
  throw InputError(
      describe("", "velocity.core", "unknown core '" + name + "'; known: rosenhead_moore, gaussian"));
}

std::vector<std::string> velocitySolverNames() {
  return {"direct", "treecode", "poisson"};
}

std::unique_ptr<VelocitySolver> makeVelocitySolver(const std::string& name) {
  if (name == "direct") return std::make_unique<DirectSolver>();
  if (name == "treecode") return std::make_unique<TreecodeSolver>();
  if (name == "poisson") return std::make_unique<PoissonSolver>();
  std::string known;
  for (const auto& n : velocitySolverNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError(describe("", "velocity.solver", "unknown solver '" + name + "'; known: " + known));
}

}  // namespace eddy
