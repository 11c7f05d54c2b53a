// Health checks after every step: a run that is going bad stops with UnstableError (exit code 1) naming the
// step, the stage ("health") and the quantity, instead of running on with garbage or stalling.
//
// Checks, each against a declared parameter (health.*):
//  - kinetic energy below zero: E = rho0 sum u . ((x - c) x omega) V is positive for any solenoidal field, so
//    a clearly negative value means the particle field no longer is one (the start of a blow-up). "Clearly":
//    below -1 % of the run's energy scale (the largest of E(0), W and the peak E so far), because a field
//    cut by kill_outside is not quite solenoidal between projections, and its estimate of a residue of
//    nearly nothing can dip a little below zero;
//  - the energy budget: E(t) <= (1 + energy_growth) * (E(0) + W(t)), with W the work done on the fluid by
//    buoyancy (the only source of energy in an unforced Boussinesq run; viscosity and remeshing only remove
//    energy). Skipped while particle operations inject vortons (jets, emitters), which bring energy in;
//  - the same budget over a trailing window of health.window seconds: E(t) - E(t - T) may exceed the work
//    done in the window, W(t) - W(t - T), by at most energy_growth * (E(t - T) + that work) plus 0.01 % of
//    the run's energy scale. The cumulative budget cannot see a residue that grows from nothing once the
//    main structure has gone (a wake of a few joules against a budget of hundreds); this check does, and
//    the floor keeps it from firing on round-off in a field that is nearly at rest;
//  - the time step: dt below the smallest time.dt a scene may set means the CFL cap is chasing a velocity
//    gradient that grows without bound (the Lagrangian bound dt max|grad u| <= C collapsing dt);
//  - the Lagrangian bound itself: a step with dt max|grad u| above health.max_strain_step turns particles
//    by more than the explicit integrator can follow (only reachable with the CFL cap off or set past it).
#pragma once

#include <cstdint>

namespace eddy {

struct HealthSettings {
  bool enabled = true;
  double energyGrowth = 0.5;    // allowed relative excess over the energy budget
  double minDt = 1e-5;          // s
  double maxStrainStep = 5.0;   // largest dt max|grad u| allowed
  double window = 5.0;          // s, the trailing window of the windowed energy budget; 0 = off
  bool energyInjected = false;  // operations add vortons: no closed budget
  // false: the diagnostics' kinetic energy is not the flow's (the bodies' no-through flow is left out of
  // it), so neither its sign nor its budget is checked.
  bool energyDefined = true;
};

struct HealthInput {
  std::int64_t step = 0;
  double dt = 0.0;
  double strainStep = 0.0;     // dt max|grad u| of the step, with grad u at its start
  double kineticEnergy = 0.0;  // J
  double initialEnergy = 0.0;  // J, at step 0
  double buoyancyWork = 0.0;   // J, work done by buoyancy since step 0
  double peakEnergy = 0.0;     // J, the largest kinetic energy since step 0
  // At the start of the trailing window (time - window, or step 0 when the run is shorter): kinetic energy
  // and buoyancy work; windowSpan is the window's actual length (s), 0 when there is none yet.
  double windowEnergy = 0.0, windowWork = 0.0, windowSpan = 0.0;
};

// Throws UnstableError when a check fails.
void checkHealth(const HealthInput& in, const HealthSettings& s);

}  // namespace eddy
