#include "sim/vortons.h"

namespace eddy {

void Vortons::reserve(std::size_t n) {
  position.reserve(n);
  vorticity.reserve(n);
  radius.reserve(n);
  volume.reserve(n);
  densityExcess.reserve(n);
  temperature.reserve(n);
  fuel.reserve(n);
}

void Vortons::clear() {
  position.clear();
  vorticity.clear();
  radius.clear();
  volume.clear();
  densityExcess.clear();
  temperature.clear();
  fuel.clear();
}

void Vortons::add(const glm::vec3& x, const glm::vec3& omega, float r, float v, float rho) {
  position.push_back(x);
  vorticity.push_back(omega);
  radius.push_back(r);
  volume.push_back(v);
  densityExcess.push_back(rho);
  temperature.push_back(0.0f);
  fuel.push_back(0.0f);
}

}  // namespace eddy
