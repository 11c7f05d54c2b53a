// Velocity from vorticity. One small interface, implementations chosen at run time by name
// (makeVelocitySolver("direct")), as the scene's "velocity.solver" parameter and the UI name them.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "sim/vortons.h"

namespace eddy {

class VelocitySolver {
 public:
  virtual ~VelocitySolver() = default;
  virtual const char* name() const = 0;
  // Velocity u(x) induced by `sources` at each point of `at`. When `gradient` is not empty it receives the
  // velocity gradient with column b = du/dx_b (so gradient[i] * w = (w . grad) u), in 1/s.
  // `at` may alias sources.position. Spans must have equal sizes (gradient may be empty).
  virtual void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                               std::span<glm::mat3> gradient = {}) = 0;
};

std::unique_ptr<VelocitySolver> makeVelocitySolver(const std::string& name);  // throws InputError if unknown
std::vector<std::string> velocitySolverNames();

}  // namespace eddy
