// The thermal stages (sim/thermo/thermo.h holds the physics):
//
// heat (after diffusion): Newtonian cooling, combustion (fuel -> heat and soot, the flame rate), and the
// thermal expansion of burned gas, which moves the vortons and tracers by the expansion sources' potential
// flow over the step. Parameters: fluid.ambient_temperature, thermo.*, combustion.*.
// Reads: vortons, tracers, context.dt. Writes: vortons (temperature, fuel, smoke, flame, position), tracers
// (position), stats.thermo (but its totals: the diagnostics stage). Profiler rows: heat, expansion.
//
// buoyancy (before surface): each vorton's buoyant density excess from its density excess, temperature
// (the equation of state) and soot, which the surface stage splats into the buoyancy grid the baroclinic
// term and the energy budget use. Empty when no vorton carries heat or soot (then the density grid serves).
// Reads: vortons. Writes: buoyantExcess. Profiler row: buoyancy.
#pragma once

#include <string>
#include <vector>

#include "engine/parameter_bindings.h"
#include "sim/stage.h"
#include "sim/thermo/thermo.h"

namespace eddy {

struct HeatSettings {
  ThermoSettings thermo;
  CombustionSettings combustion;
};

class HeatStage final : public Stage {
 public:
  static const ParameterBindings<ThermoSettings>& thermoBindings();
  static const ParameterBindings<CombustionSettings>& combustionBindings();
  // Reads the thermal settings from `p` (with fluid.ambient_density from the vorticity source's bindings).
  static HeatSettings read(const ParameterSet& p);
  // Throws InputError naming `file` and the field when the settings contradict each other (an ignition
  // temperature at or below the ambient one would burn all fuel at once, everywhere).
  static void validate(const ParameterSet& p, const std::string& file);
  const char* name() const override { return "heat"; }
  void configure(const ParameterSet& p) override { settings_ = read(p); }
  void run(SimState& state, StepContext& context) override;

 private:
  HeatSettings settings_;
  std::vector<float> sources_;
  std::vector<glm::vec3> push_;
};

class BuoyancyStage final : public Stage {
 public:
  const char* name() const override { return "buoyancy"; }
  void configure(const ParameterSet& p) override { thermo_ = HeatStage::read(p).thermo; }
  void run(SimState& state, StepContext& context) override;

 private:
  ThermoSettings thermo_;
};

// Whether any vorton carries heat, fuel or soot (the thermal stages and grids are skipped otherwise).
bool carriesThermal(const Vortons& v);

}  // namespace eddy
