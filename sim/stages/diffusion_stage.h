// The diffusion stage: viscous diffusion of the vorticity and diffusion of the density excess, temperature,
// fuel and soot, each with its own coefficient, by particle strength exchange (sim/dynamics/pse.h), as
// explicit Euler sub-steps after advection (operator splitting), each within the PSE stability limit
// dt <= 0.125 eps^2 / nu (eps the largest core radius, cutoff 3 eps, nu the largest coefficient). Every field
// is conserved (sum q V) to its precision's round-off. Skipped when all coefficients are 0. Parameters:
// fluid.viscosity, fluid.density_diffusivity, fluid.heat_diffusivity, fluid.fuel_diffusivity,
// fluid.smoke_diffusivity. All fields share one neighbour pass per sub-step (pseRatesCarried). Bodies and
// the plane that have a temperature conduct heat into the fluid through the same operator, by images
// (sim/bodies/body_heat.h), in every sub-step.
// Reads: vortons, the bodies, context.dt. Writes: vortons (vorticity, densityExcess, temperature, fuel,
// smoke), stats.thermo.bodyHeat. Profiler row: diffusion.
#pragma once

#include <optional>
#include <vector>

#include "engine/parameter_bindings.h"
#include "sim/bodies/body_heat.h"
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
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;
  // The surfaces that conduct heat (those with a temperature: sim/bodies/body_heat.h).
  void setWall(const std::optional<Plane>& wall) { wall_ = wall; }
  // The bodies: those with a heat capacity cool (or warm) by the heat they give the fluid.
  void setBodies(std::vector<Body>* bodies) { bodies_ = bodies; }

 private:
  DiffusionSettings settings_;
  double ambientTemperature_ = 293.15, heatPerKelvin_ = 0.0;  // K; rho0 c_p, J/(m^3 K)
  std::optional<Plane> wall_;
  std::vector<Body>* bodies_ = nullptr;
  std::vector<double> bodyRate_;  // per body: sum_i V_i dT_i/dt of its wall term (K m^3/s), one sub-step
  SurfaceConduction conduction_;
  CellList cells_;
  std::vector<glm::vec3> rateOmega_;
  std::vector<float> rateDensity_;
  std::vector<double> rateT_, rateY_, rateS_;
};

}  // namespace eddy
