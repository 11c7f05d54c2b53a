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
  smoke.reserve(n);
  flame.reserve(n);
  age.reserve(n);
}

void Vortons::clear() {
  position.clear();
  vorticity.clear();
  radius.clear();
  volume.clear();
  densityExcess.clear();
  temperature.clear();
  fuel.clear();
  smoke.clear();
  flame.clear();
  age.clear();
}

void Vortons::add(const glm::vec3& x, const glm::vec3& omega, float r, float v, float rho) {
  position.push_back(x);
  vorticity.push_back(omega);
  radius.push_back(r);
  volume.push_back(v);
  densityExcess.push_back(rho);
  temperature.push_back(0.0);
  fuel.push_back(0.0);
  smoke.push_back(0.0);
  flame.push_back(0.0f);
  age.push_back(0.0f);
}

namespace {
template <typename T>
void compact(std::vector<T>& v, const std::vector<char>& flag) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!flag[i]) v[out++] = v[i];
  }
  v.resize(out);
}
}  // namespace

void removeFlagged(Vortons& v, const std::vector<char>& flag) {
  compact(v.position, flag);
  compact(v.vorticity, flag);
  compact(v.radius, flag);
  compact(v.volume, flag);
  compact(v.densityExcess, flag);
  compact(v.temperature, flag);
  compact(v.fuel, flag);
  compact(v.smoke, flag);
  compact(v.flame, flag);
  compact(v.age, flag);
}

void removeFlagged(Tracers& t, const std::vector<char>& flag) {
  compact(t.position, flag);
  compact(t.age, flag);
  compact(t.density, flag);
}

}  // namespace eddy
