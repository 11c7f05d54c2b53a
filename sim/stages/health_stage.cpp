#include "sim/stages/health_stage.h"

#include <algorithm>

#include <glm/geometric.hpp>

#include "sim/stages/vorticity_source.h"

namespace eddy {

const ParameterBindings<HealthSettings>& HealthStage::bindings() {
  using S = HealthSettings;
  static const auto b =
      ParameterBindings<S>()
          .flag(
              "health.check", &S::enabled,
              "Stop the run (exit 1) when kinetic energy turns negative, exceeds its budget (initial energy "
              "plus buoyancy work) by more than health.energy_growth, or dt falls below time.dt's minimum.")
          .real("health.energy_growth", &S::energyGrowth, 0.0, 1e3, "",
                "Allowed relative excess of kinetic energy over its budget before the run is stopped. A "
                "blow-up exceeds it by orders of magnitude; a coarse buoyant scene's budget closes only to "
                "10-20 % (the baroclinic source comes from the density grid, the work from the vortons).")
          .real("health.max_strain_step", &S::maxStrainStep, 0.1, 1e3, "",
                "Largest dt * max|grad u| a step may take before the run is stopped (the CFL cap keeps it at "
                "time.cfl).")
          .real("health.window", &S::window, 0.0, 1e4, "s",
                "Trailing window of the windowed energy budget: energy gained in it beyond the buoyancy work "
                "done in it (by more than health.energy_growth) stops the run; 0 turns that check off.");
  return b;
}

void HealthStage::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  settings_.minDt = p.spec("time.dt").minimum;
  settings_.energyInjected = energyInjected_;
  settings_.energyDefined = energyDefined_;
  const VorticitySettings v = VorticitySource::bindings().read(p);
  buoyancy_ = v.gravity * v.baroclinicScale;
}

// Power of the buoyancy force on the fluid, sum rho'_i V_i g . u_i (W).
double HealthStage::buoyancyPower(const SimState& state) const {
  const Vortons& v = state.vortons;
  double p = 0.0;
  const bool thermal = state.buoyantExcess.size() == v.size();
  for (std::size_t i = 0; i < v.size() && i < state.velocity.size(); ++i) {
    const float excess = thermal ? state.buoyantExcess[i] : v.densityExcess[i];
    p += double(excess) * v.volume[i] * glm::dot(buoyancy_, state.velocity[i]);
  }
  return p;
}

void HealthStage::start(SimState& state) {
  initialEnergy_ = state.stats.diagnostics.kineticEnergy;
  peakEnergy_ = initialEnergy_;
  state.stats.buoyancyWork = 0.0;
  power_ = buoyancyPower(state);
  history_.clear();
  history_.push_back({state.stats.time, initialEnergy_, 0.0});
}

void HealthStage::writeState(ArchiveWriter& out) const {
  out.beginSection("health");
  out.f64(initialEnergy_);
  out.f64(peakEnergy_);
  out.f64(power_);
  const std::vector<Sample> samples(history_.begin(), history_.end());
  out.array(samples);
}

void HealthStage::readState(ArchiveReader& in) {
  in.expectSection("health");
  initialEnergy_ = in.f64();
  peakEnergy_ = in.f64();
  power_ = in.f64();
  const std::vector<Sample> samples = in.array<Sample>();
  history_.assign(samples.begin(), samples.end());
}

void HealthStage::run(SimState& state, StepContext& context) {
  auto scope = context.profiler.scope("health");
  const double power = buoyancyPower(state);
  state.stats.buoyancyWork += 0.5 * (power_ + power) * context.dt;
  power_ = power;
  HealthInput h;
  h.step = state.stats.step;
  h.dt = context.dt;
  h.strainStep = state.strainStep;
  h.kineticEnergy = state.stats.diagnostics.kineticEnergy;
  h.initialEnergy = initialEnergy_;
  h.buoyancyWork = state.stats.buoyancyWork;
  peakEnergy_ = std::max(peakEnergy_, h.kineticEnergy);
  h.peakEnergy = peakEnergy_;
  // The window starts at the newest sample at least `window` old (step 0 while the run is shorter).
  const double now = state.stats.time;
  while (history_.size() > 1 && history_[1].time <= now - settings_.window) history_.pop_front();
  if (!history_.empty()) {
    h.windowEnergy = history_.front().energy;
    h.windowWork = history_.front().work;
    h.windowSpan = now - history_.front().time;
  }
  history_.push_back({now, h.kineticEnergy, h.buoyancyWork});
  checkHealth(h, settings_);
}

}  // namespace eddy
