// The health stage: the energy budget and the checks that stop a run going bad (sim/health.h). It
// integrates the work done by buoyancy, W = int sum rho'_i V_i g . u_i dt (rho' the buoyant excess)
// (trapezoidal, g scaled like the baroclinic term), and stops the run (UnstableError, exit 1) when the
// kinetic energy turns negative, exceeds E(0) + W by more than health.energy_growth (over the whole run, or
// over the last health.window seconds), or dt leaves the Lagrangian stability bound or falls below time.dt's
// minimum. Parameters: health.*. Reads: vortons, buoyantExcess, velocity, stats, strainStep, context.dt.
// Writes: stats.buoyancyWork. Profiler row: health.
#pragma once

#include <deque>

#include "engine/archive.h"

#include "engine/parameter_bindings.h"
#include "sim/health.h"
#include "sim/stage.h"

namespace eddy {

class HealthStage final : public Stage {
 public:
  static const ParameterBindings<HealthSettings>& bindings();
  const char* name() const override { return "health"; }
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;
  // Operations that add vortons (jets, emitters) inject energy: then no budget closes.
  void setEnergyInjected(bool injected) { energyInjected_ = injected; }
  // Bodies: the diagnostics' energy leaves out their flow (HealthSettings::energyDefined).
  void setEnergyDefined(bool defined) { energyDefined_ = defined; }
  // Step 0: the energy the budget starts from and the buoyancy power at x_0.
  void start(SimState& state);
  // The budget's running state (energy at step 0, peak, buoyancy power, the window's samples), for
  // checkpoints: a restored stage continues exactly as the one that was written.
  void writeState(ArchiveWriter& out) const;
  void readState(ArchiveReader& in);

 private:
  double buoyancyPower(const SimState& state) const;

  HealthSettings settings_;
  glm::vec3 buoyancy_{0.0f};  // g times vorticity.baroclinic, m/s^2
  bool energyInjected_ = false;
  bool energyDefined_ = true;
  double initialEnergy_ = 0.0, peakEnergy_ = 0.0, power_ = 0.0;
  struct Sample {
    double time, energy, work;
  };
  std::deque<Sample> history_;  // (t, E, W) of the steps within the trailing window, and one before it
};

}  // namespace eddy
