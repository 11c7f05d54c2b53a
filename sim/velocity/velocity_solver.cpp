#include "sim/velocity/velocity_solver.h"

#include "engine/error.h"
#include "sim/velocity/direct_solver.h"

namespace eddy {

std::vector<std::string> velocitySolverNames() { return {"direct"}; }

std::unique_ptr<VelocitySolver> makeVelocitySolver(const std::string& name) {
  if (name == "direct") return std::make_unique<DirectSolver>();
  std::string known;
  for (const auto& n : velocitySolverNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError(describe("", "velocity.solver", "unknown solver '" + name + "'; known: " + known));
}

}  // namespace eddy
