#include "sim/thermo/thermo_stages.h"

#include <algorithm>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/stages/vorticity_source.h"

namespace eddy {

const ParameterBindings<ThermoSettings>& HeatStage::thermoBindings() {
  using S = ThermoSettings;
  static const auto b =
      ParameterBindings<S>()
          .real("fluid.ambient_temperature", &S::ambientTemperature, 1.0, 1e4, "K",
                "Absolute temperature of the ambient fluid; vortons carry their temperature above it.")
          .choice("thermo.equation_of_state", &S::state, equationsOfState(),
                  "How temperature sets density: ideal_gas (rho0 T0 / T, a gas at constant pressure), linear "
                  "(rho0 (1 - beta T'), a liquid) or none (temperature is a passive dye).")
          .real("thermo.expansion_coefficient", &S::expansionCoefficient, 0.0, 1.0, "1/K",
                "beta of the linear equation of state (water near 20 C: 2.07e-4).")
          .real("thermo.heat_capacity", &S::heatCapacity, 1.0, 1e6, "J/(kg K)",
                "Specific heat c_p of the fluid (air 1005, water 4182): heat content is rho0 c_p T' V.")
          .real("thermo.cooling_rate", &S::coolingRate, 0.0, 1e3, "1/s",
                "Newtonian heat loss (radiation) of every vorton toward the ambient temperature; 0 = none.");
  return b;
}

const ParameterBindings<CombustionSettings>& HeatStage::combustionBindings() {
  using S = CombustionSettings;
  static const auto b =
      ParameterBindings<S>()
          .flag("combustion.enabled", &S::enabled, "Fuel burns where it is above the ignition temperature.")
          .real("combustion.ignition_temperature", &S::ignitionTemperature, 1.0, 1e4, "K",
                "Absolute temperature at which fuel starts to burn; must exceed fluid.ambient_temperature.")
          .real("combustion.rate", &S::rate, 0.0, 1e6, "1/s",
                "Pre-exponential factor A of the burning rate k = A exp(-Ta / T): fuel fraction Y decays as "
                "dY/dt = -k Y above ignition.")
          .real("combustion.activation_temperature", &S::activationTemperature, 0.0, 1e6, "K",
                "Arrhenius activation temperature Ta (activation energy / gas constant); 0 = constant rate.")
          .real("combustion.heat", &S::heat, 0.0, 1e9, "J/kg",
                "Heat of combustion per kg of fuel burned (propane 4.6e7): T' rises by dY heat / c_p.")
          .real("combustion.smoke_yield", &S::smokeYield, 0.0, 1.0, "kg/kg",
                "Soot made per kg of fuel burned.")
          .flag("combustion.expansion", &S::expansion,
                "Burned gas expands (the equation of state's volume change), pushing the fluid outward.");
  return b;
}

HeatSettings HeatStage::read(const ParameterSet& p) {
  HeatSettings s;
  s.thermo = thermoBindings().read(p);
  s.thermo.ambientDensity = VorticitySource::bindings().read(p).ambientDensity;
  s.combustion = combustionBindings().read(p);
  return s;
}

void HeatStage::validate(const ParameterSet& p, const std::string& file) {
  const HeatSettings s = read(p);
  if (s.combustion.enabled && !(s.combustion.ignitionTemperature > s.thermo.ambientTemperature)) {
    throw InputError(describe(
        file, "parameters.combustion.ignition_temperature",
        "must exceed fluid.ambient_temperature (" + std::to_string(s.thermo.ambientTemperature) +
            " K), or all fuel would burn at once everywhere; got " +
            std::to_string(s.combustion.ignitionTemperature) + " K (or set combustion.enabled to false)"));
  }
}

bool carriesThermal(const Vortons& v) {
  return parallel::reduce(
      0, v.size(), false,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
          if (v.temperature[i] != 0.0 || v.fuel[i] != 0.0 || v.smoke[i] != 0.0) return true;
        return false;
      },
      [](bool a, bool b) { return a || b; });
}

void HeatStage::run(SimState& state, StepContext& context) {
  Vortons& v = state.vortons;
  ThermoStepStats& t = state.stats.thermo;
  t.heatReleased = t.fuelBurned = t.heatLost = 0.0;
  t.burning = 0;
  t.maxExpansionSpeed = 0.0;
  if (v.empty() || !carriesThermal(v)) {
    std::fill(v.flame.begin(), v.flame.end(), 0.0f);
    return;
  }
  const double dt = context.dt;
  {
    auto scope = context.profiler.scope("heat");
    t.heatLost = cool(v, dt, settings_.thermo);
    const ReactionTotals r = react(v, dt, settings_.thermo, settings_.combustion, &sources_);
    t.heatReleased = r.heatReleased;
    t.fuelBurned = r.fuelBurned;
    t.burning = r.burning;
    t.totalHeatReleased += r.heatReleased;
    t.totalFuelBurned += r.fuelBurned;
    checkFinite(v.temperature, "heat", state.stats.step);
  }
  if (t.burning > 0 && settings_.combustion.expansion) {
    auto scope = context.profiler.scope("expansion");
    // Forward Euler over the step with the sources of the heat released in it; both particle kinds move
    // with the same field, so tracers stay with the expanding gas.
    for (int kind = 0; kind < 2; ++kind) {
      std::vector<glm::vec3>& x = kind == 0 ? v.position : state.tracers.position;
      if (x.empty()) continue;
      push_.resize(x.size());
      expansionVelocity(v, sources_, x, push_);
      double fastest = 0.0;
      for (std::size_t i = 0; i < x.size(); ++i) {
        fastest = std::max(fastest, double(glm::length(push_[i])));
        x[i] += float(dt) * push_[i];
      }
      t.maxExpansionSpeed = std::max(t.maxExpansionSpeed, fastest);
    }
    checkFinite(v.position, "expansion", state.stats.step);
  }
}

void BuoyancyStage::run(SimState& state, StepContext& context) {
  const Vortons& v = state.vortons;
  if (v.empty() || !carriesThermal(v)) {
    state.buoyantExcess.clear();
    return;
  }
  auto scope = context.profiler.scope("buoyancy");
  state.buoyantExcess.resize(v.size());
  parallel::forEach(
      0, v.size(),
      [&](std::size_t i) {
        state.buoyantExcess[i] = buoyantExcess(v.densityExcess[i], v.temperature[i], v.smoke[i], thermo_);
      },
      4096);
}

}  // namespace eddy
