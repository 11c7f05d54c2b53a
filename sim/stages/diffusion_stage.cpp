#include "sim/stages/diffusion_stage.h"

#include <algorithm>
#include <cmath>

#include "sim/dynamics/pse.h"
#include "sim/thermo/thermo_stages.h"

namespace eddy {

const ParameterBindings<DiffusionSettings>& DiffusionStage::bindings() {
  using S = DiffusionSettings;
  static const auto b =
      ParameterBindings<S>()
          .real("fluid.viscosity", &S::viscosity, 0.0, 10.0, "m^2/s",
                "Kinematic viscosity: vorticity diffuses by particle strength exchange (0 = inviscid).")
          .real("fluid.density_diffusivity", &S::densityDiffusivity, 0.0, 10.0, "m^2/s",
                "Diffusivity of the vortons' density excess, by the same particle strength exchange.")
          .real("fluid.heat_diffusivity", &S::heatDiffusivity, 0.0, 10.0, "m^2/s",
                "Thermal diffusivity kappa of the vortons' temperature (air 2.2e-5).")
          .real("fluid.fuel_diffusivity", &S::fuelDiffusivity, 0.0, 10.0, "m^2/s",
                "Diffusivity of the vortons' fuel mass fraction.")
          .real("fluid.smoke_diffusivity", &S::smokeDiffusivity, 0.0, 10.0, "m^2/s",
                "Diffusivity of the vortons' soot concentration.");
  return b;
}

void DiffusionStage::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  const ThermoSettings thermo = HeatStage::read(p).thermo;
  ambientTemperature_ = thermo.ambientTemperature;
  heatPerKelvin_ = thermo.ambientDensity * thermo.heatCapacity;
}

void DiffusionStage::run(SimState& state, StepContext& context) {
  const DiffusionSettings& s = settings_;
  Vortons& v = state.vortons;
  state.stats.thermo.bodyHeat = 0.0;
  const float nuMax =
      std::max({s.viscosity, s.densityDiffusivity, s.heatDiffusivity, s.fuelDiffusivity, s.smokeDiffusivity});
  if (!(nuMax > 0.0f) || v.empty()) return;
  auto scope = context.profiler.scope("diffusion");
  float eps = 0.0f;
  for (float r : v.radius) eps = std::max(eps, r);
  const double limit = 0.125 * double(eps) * eps / nuMax;
  const int substeps = std::max(1, int(std::ceil(context.dt / limit)));
  const float h = float(context.dt / substeps);
  const std::size_t n = v.size();
  cells_.build(v.position, CellList::cellSizeFor(pseCutoff(eps)));
  rateOmega_.resize(n);
  rateDensity_.resize(n);
  rateT_.resize(n);
  rateY_.resize(n);
  rateS_.resize(n);
  const PseCoefficients nu{s.viscosity, s.densityDiffusivity, s.heatDiffusivity, s.fuelDiffusivity,
                           s.smokeDiffusivity};
  if (s.heatDiffusivity > 0.0f)
    conduction_.prepare(v, bodies_ ? std::span<const Body>(*bodies_) : std::span<const Body>(), wall_,
                        ambientTemperature_, eps);
  const bool conducting = s.heatDiffusivity > 0.0f && !conduction_.empty();
  PseCarriedRates rates{rateOmega_, rateDensity_, rateT_, rateY_, rateS_};
  const std::size_t bodyCount = bodies_ ? bodies_->size() : 0;
  std::vector<double> bodyHeat(bodyCount, 0.0);  // J each body gives the fluid over the step
  for (int k = 0; k < substeps; ++k) {
    pseRatesCarried(v.position, v.volume, {v.vorticity, v.densityExcess, v.temperature, v.fuel, v.smoke},
                    cells_, nu, eps, rates);
    if (conducting) {
      bodyRate_.assign(bodyCount, 0.0);
      state.stats.thermo.bodyHeat +=
          heatPerKelvin_ * double(h) * conduction_.addRates(v, s.heatDiffusivity, rateT_, bodyRate_);
      for (std::size_t b = 0; b < bodyCount; ++b) bodyHeat[b] += heatPerKelvin_ * double(h) * bodyRate_[b];
    }
    for (std::size_t i = 0; i < n; ++i) {
      v.vorticity[i] += h * rateOmega_[i];
      v.densityExcess[i] += h * rateDensity_[i];
      v.temperature[i] += double(h) * rateT_[i];
      v.fuel[i] += double(h) * rateY_[i];
      v.smoke[i] += double(h) * rateS_[i];
    }
  }
  // A body with a heat capacity loses what it gave (explicit in time: its temperature acts through the
  // step, the fluid's response to it is already in the sub-steps).
  for (std::size_t b = 0; b < bodyCount; ++b) {
    Body& body = (*bodies_)[b];
    if (!(body.heatCapacity > 0.0) || bodyHeat[b] == 0.0) continue;
    body.temperature = std::max(1.0, body.temperature - bodyHeat[b] / (body.mass() * body.heatCapacity));
  }
  checkFinite(v.vorticity, "diffusion", state.stats.step);
}

}  // namespace eddy
