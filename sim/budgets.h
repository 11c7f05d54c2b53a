// Totals one scene may create, whatever the number of emitters and operations, so that a small scene file
// cannot ask for unbounded memory or work. The emitters check the initial particles at load; the particle
// operations check again before every emission (counts at load, rates and jets at every step).
#pragma once

#include <cstddef>

namespace eddy {

struct ParticleBudget {
  std::size_t maxVortons = 2'000'000;   // ~0.5 KB each with the solver's and integrator's per-vorton arrays
  std::size_t maxTracers = 4'000'000;   // ~70 bytes each
};

}  // namespace eddy
