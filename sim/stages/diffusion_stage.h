// The diffusion stage: viscous diffusion of the vorticity and diffusion of the density excess, temperature,
// fuel and soot, each with its own coefficient, by particle strength exchange (sim/dynamics/pse.h), as
// explicit Euler sub-steps after advection (operator splitting), each within the PSE stability limit
// dt <= 0.125 eps^2 / nu (eps the largest core radius, cutoff 3 eps, nu the largest coefficient). Every field
// is conserved (sum q V) to its precision's round-off. Skipped when all coefficients are 0. Parameters:
// fluid.viscosity, fluid.density_diffusivity, fluid.heat_diffusivity, fluid.fuel_diffusivity,
// fluid.smoke_diffusivity. All fields share one neighbour pass per sub-step (pseRatesCarried).
// Reads: vortons, context.dt. Writes: vortons (vorticity, densityExcess, temperature, fuel, smoke).
// Profiler row: diffusion.
#pragma once

#include <vector>

#include "engine/parameter_bindings.h"
#include "sim/neighbors/cell_list.h"
#include "sim/stage.h"

namespace eddy {

struct DiffusionSettings {
  float viscosity = 0.0f;           // m^2/s
  float densityDiffusivity = 0.0f;  // m^2/s
  float heatDiffusivity = 0.0f;     // m^2/s (thermal diffusivity kappa)
  float fuelDiffusivity = 0.0f;     // m^2/s
  float smokeDiffusivity = 0.0f;    // m^2/s
};

class DiffusionStage final : public Stage {
 public:
  static const ParameterBindings<DiffusionSettings>& bindings();
  const char* name() const override { return "diffusion"; }
  void configure(const ParameterSet& p) override { settings_ = bindings().read(p); }
  void run(SimState& state, StepContext& context) override;

 private:
  DiffusionSettings settings_;
  CellList cells_;
  std::vector<glm::vec3> rateOmega_;
  std::vector<float> rateDensity_;
  std::vector<double> rateT_, rateY_, rateS_;
};

}  // namespace eddy
