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
  bool energyInjected = false;  // operations add vortons: no closed budget
};

struct HealthInput {
  std::int64_t step = 0;
  double dt = 0.0;
  double strainStep = 0.0;     // dt max|grad u| of the step, with grad u at its start
  double kineticEnergy = 0.0;  // J
  double initialEnergy = 0.0;  // J, at step 0
  double buoyancyWork = 0.0;   // J, work done by buoyancy since step 0
  double peakEnergy = 0.0;     // J, the largest kinetic energy since step 0
};

// Throws UnstableError when a check fails.
void checkHealth(const HealthInput& in, const HealthSettings& s);

}  // namespace eddy
