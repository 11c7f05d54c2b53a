// Totals one scene may create, whatever the number of emitters and operations, so that a small scene file
// cannot ask for unbounded memory or work. The emitters check the initial particles at load; the particle
// operations check again before every emission (counts at load, rates and jets at every step).
#pragma once

#include <cstddef>

namespace eddy {

// The defaults fit a desktop machine; the embedding program (World::setBudget) or the person running the CLI
// (`--max-vortons`, `--max-tracers`) may raise them, never the scene file itself.
struct ParticleBudget {
  std::size_t maxVortons = 2'000'000;  // ~0.5 KB each with the solver's and integrator's per-vorton arrays
  std::size_t maxTracers = 4'000'000;  // ~70 bytes each
};

// The most either may be raised to: beyond these the particles alone need tens of gigabytes.
inline constexpr long long kMaxVortonBudget = 100'000'000;
inline constexpr long long kMaxTracerBudget = 1'000'000'000;

// How to raise the budget, for the messages that refuse a scene over it.
inline constexpr const char* kRaiseVortonBudget = "eddy run/render --max-vortons N raises it";
inline constexpr const char* kRaiseTracerBudget = "eddy run/render --max-tracers N raises it";

}  // namespace eddy
