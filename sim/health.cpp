#include "sim/health.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "engine/error.h"

namespace eddy {
namespace {

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

[[noreturn]] void fail(const HealthInput& in, const std::string& what) {
  throw UnstableError("simulation became unstable in stage 'health' at step " + std::to_string(in.step) +
                      ": " + what +
                      "; try a smaller time.dt or time.cfl, or remeshing (remesh.period) if it is off");
}

}  // namespace

void checkHealth(const HealthInput& in, const HealthSettings& s) {
  if (!s.enabled) return;
  const double budget = in.initialEnergy + std::max(0.0, in.buoyancyWork);
  // Round-off floor: a field that starts at rest has E ~ 0 and W ~ 0 for the first steps.
  const double scale =
      std::max({std::abs(in.initialEnergy), std::abs(in.buoyancyWork), in.peakEnergy, 1e-12});
  if (s.energyDefined && in.kineticEnergy < -1e-2 * scale) {
    fail(in, "kinetic_energy = " + fmt(in.kineticEnergy) + " J is negative (budget " + fmt(budget) + " J)");
  }
  if (s.energyDefined && !s.energyInjected &&
      in.kineticEnergy > (1.0 + s.energyGrowth) * budget + 1e-3 * scale) {
    fail(in, "kinetic_energy = " + fmt(in.kineticEnergy) + " J exceeds the energy budget " + fmt(budget) +
                 " J (initial " + fmt(in.initialEnergy) + " J + buoyancy work " + fmt(in.buoyancyWork) +
                 " J) by more than health.energy_growth = " + fmt(s.energyGrowth));
  }
  if (s.energyDefined && !s.energyInjected && s.window > 0.0 && in.windowSpan > 0.0) {
    const double work = std::max(0.0, in.buoyancyWork - in.windowWork);
    const double growth = in.kineticEnergy - in.windowEnergy - work;
    if (growth > s.energyGrowth * (in.windowEnergy + work) + 1e-4 * scale) {
      fail(in, "kinetic_energy grew from " + fmt(in.windowEnergy) + " J to " + fmt(in.kineticEnergy) +
                   " J in the last " + fmt(in.windowSpan) + " s while buoyancy did " + fmt(work) +
                   " J of work, more than health.energy_growth = " + fmt(s.energyGrowth) +
                   " allows over health.window");
    }
  }
  if (in.strainStep > s.maxStrainStep) {
    fail(in, "dt max|grad u| = " + fmt(in.strainStep) +
                 " exceeds health.max_strain_step = " + fmt(s.maxStrainStep) + " (dt = " + fmt(in.dt) +
                 " s is past the Lagrangian stability bound)");
  }
  if (in.step > 0 && in.dt < s.minDt) {
    fail(in, "dt = " + fmt(in.dt) + " s fell below time.dt's minimum " + fmt(s.minDt) +
                 " s (the CFL cap follows a velocity gradient that keeps growing)");
  }
}

}  // namespace eddy
