// Vortons: particles carrying vorticity and scalars, stored as structure-of-arrays so hot loops stream one
// field at a time. A vorton j stands for a blob of volume volume[j] and core radius radius[j] (the kernel's
// regularization length) with vorticity vorticity[j] (1/s); its "strength" is vorticity * volume (m^3/s).
// densityExcess is density above ambient (kg/m^3). The thermal scalars (sim/thermo) are doubles: their
// budgets (heat, fuel burned, soot made) must close to far better than float round-off over a run.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace eddy {

struct Vortons {
  std::vector<glm::vec3> position;   // m
  std::vector<glm::vec3> vorticity;  // 1/s
  std::vector<float> radius;         // m, core radius
  std::vector<float> volume;         // m^3
  std::vector<float> densityExcess;  // kg/m^3 above ambient
  std::vector<double> temperature;   // K above fluid.ambient_temperature
  std::vector<double> fuel;          // fuel mass fraction, [0, 1]
  std::vector<double> smoke;         // soot concentration, kg/m^3
  std::vector<float> flame;          // heat release rate of the last reaction step, W/m^3 (rendering)
  std::vector<float> age;            // s since emission

  std::size_t size() const { return position.size(); }
  bool empty() const { return position.empty(); }
  void reserve(std::size_t n);
  void clear();
  // Appends one vorton; scalars default to zero.
  void add(const glm::vec3& x, const glm::vec3& omega, float radius, float volume,
           float densityExcess = 0.0f);
};

// Passive tracers: advected by the flow, carrying an age and the density they sample from the grid.
struct Tracers {
  std::vector<glm::vec3> position;  // m
  std::vector<float> age;           // s since emission
  std::vector<float> density;       // kg/m^3, the density excess sampled at the tracer after each step
  std::size_t size() const { return position.size(); }
  bool empty() const { return position.empty(); }
  void add(const glm::vec3& x) {
    position.push_back(x);
    age.push_back(0.0f);
    density.push_back(0.0f);
  }
  void clear() {
    position.clear();
    age.clear();
    density.clear();
  }
};

// Removes the elements whose flag is set from every field, keeping the others' order (a stable compaction).
void removeFlagged(Vortons& v, const std::vector<char>& flag);
void removeFlagged(Tracers& t, const std::vector<char>& flag);

}  // namespace eddy
