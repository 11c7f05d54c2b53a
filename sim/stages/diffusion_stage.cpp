#include "sim/stages/diffusion_stage.h"

#include <algorithm>
#include <cmath>

#include "sim/dynamics/pse.h"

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

void DiffusionStage::run(SimState& state, StepContext& context) {
  const DiffusionSettings& s = settings_;
  Vortons& v = state.vortons;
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
  for (int k = 0; k < substeps; ++k) {
    if (s.viscosity > 0.0f) {
      pseRates(v.position, v.volume, v.vorticity, cells_, s.viscosity, eps, rateOmega_);
      for (std::size_t i = 0; i < n; ++i) v.vorticity[i] += h * rateOmega_[i];
    }
    if (s.densityDiffusivity > 0.0f) {
      pseRates(v.position, v.volume, v.densityExcess, cells_, s.densityDiffusivity, eps, rateDensity_);
      for (std::size_t i = 0; i < n; ++i) v.densityExcess[i] += h * rateDensity_[i];
    }
    for (auto [field, nu] :
         {std::pair{&v.temperature, s.heatDiffusivity}, std::pair{&v.fuel, s.fuelDiffusivity},
          std::pair{&v.smoke, s.smokeDiffusivity}}) {
      if (!(nu > 0.0f)) continue;
      rateScalar_.resize(n);
      pseRates(v.position, v.volume, *field, cells_, nu, eps, rateScalar_);
      for (std::size_t i = 0; i < n; ++i) (*field)[i] += double(h) * rateScalar_[i];
    }
  }
  checkFinite(v.vorticity, "diffusion", state.stats.step);
}

}  // namespace eddy
