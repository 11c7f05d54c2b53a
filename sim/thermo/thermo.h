// Heat, smoke and combustion on the vortons (after Gourlay's parts 10 and 11, with an exact fuel-to-heat
// exchange, an Arrhenius rate and the ideal gas's thermal expansion).
//
// Each vorton carries a temperature T' above the ambient T0 (K), a fuel mass fraction Y, a soot
// concentration S (kg/m^3) and, for rendering, the heat release rate of its last reaction step (W/m^3).
// Heat content is Boussinesq: Q = sum rho0 c_p T' V (J), with rho0 = fluid.ambient_density.
//
// Equation of state (the density the baroclinic term and the energy budget see), per vorton:
//   ideal_gas  rho = rho0 T0 / (T0 + T')   (a gas at constant pressure: low Mach number)
//   linear     rho = rho0 (1 - beta T')    (a liquid: beta = thermo.expansion_coefficient)
//   none       rho = rho0                  (temperature is a passive dye)
// plus the soot's own mass (S, kg/m^3) and the vorton's densityExcess; the fuel's molar mass is taken equal
// to the ambient's. The buoyant density excess rho - rho0 is what the surface stage splats for buoyancy.
//
// Combustion, where Y > 0 and T0 + T' >= combustion.ignition_temperature (oxidizer in excess everywhere):
//   dY/dt = -k Y,  k = A exp(-Ta / (T0 + T'))      (A = combustion.rate, Ta = activation temperature)
// integrated exactly over the step at the step's temperature: dY = Y (1 - exp(-k dt)), never more than Y.
// The fuel burned releases H per kg (combustion.heat): T' += dY H / c_p, so the heat content rises by exactly
// rho0 H dY V, and soot grows by combustion.smoke_yield * rho0 dY. Thermal expansion: the burned parcel's
// volume grows by rho_before / rho_after (the equation of state), a point source of strength
//   q_j = V_j ln(rho_before / rho_after) / dt   (m^3/s)
// whose potential flow u(x) = sum_j q_j (x - x_j) / (4 pi (|x - x_j|^2 + delta_j^2)^{3/2}) (delta_j the core
// radius) pushes the vortons and tracers apart during the step. The particles' volumes are kept (so heat,
// fuel and soot content are conserved by the expansion): their spreading lowers the splatted temperature.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "engine/registry.h"
#include "sim/vortons.h"

namespace eddy {

enum class EquationOfState { IdealGas, Linear, None };
// "ideal_gas", "linear", "none", as thermo.equation_of_state takes them.
const Choices<EquationOfState>& equationsOfState();

struct ThermoSettings {
  double ambientTemperature = 293.15;  // T0, K
  double ambientDensity = 1000.0;      // rho0, kg/m^3 (fluid.ambient_density)
  EquationOfState state = EquationOfState::IdealGas;
  double expansionCoefficient = 2.07e-4;  // beta, 1/K (linear)
  double heatCapacity = 1005.0;           // c_p, J/(kg K)
  double coolingRate = 0.0;               // 1/s: Newtonian loss of T' (radiation), 0 = none
};

struct CombustionSettings {
  bool enabled = true;
  double ignitionTemperature = 600.0;  // K, absolute
  double rate = 20.0;                  // A, 1/s
  double activationTemperature = 0.0;  // Ta, K; 0 = the rate is A at any temperature above ignition
  double heat = 4.5e7;                 // H, J/kg of fuel
  double smokeYield = 0.02;            // kg of soot per kg of fuel burned
  bool expansion = true;               // the thermal expansion of burned gas moves the fluid
};

// rho / rho0 of the equation of state at T' above ambient (positive; clamped where linear would go <= 0).
double densityRatio(double temperatureExcess, const ThermoSettings& s);
// The vorton's buoyant density excess rho - rho0 (kg/m^3): its densityExcess, the equation of state and soot.
float buoyantExcess(float densityExcess, double temperatureExcess, double smoke, const ThermoSettings& s);

struct ReactionTotals {
  double fuelBurned = 0.0;    // kg: sum rho0 (Y_before - Y_after) V
  double heatReleased = 0.0;  // J: sum rho0 c_p (T'_after - T'_before) V
  double smokeMade = 0.0;     // kg: sum (S_after - S_before) V
  std::size_t burning = 0;    // vortons that reacted
};

// One reaction step of length dt (s) on every vorton. Writes fuel, temperature, smoke and flame, and, when
// `sources` is not null, each vorton's expansion source strength q_j (m^3/s; 0 where nothing burned).
ReactionTotals react(Vortons& v, double dt, const ThermoSettings& thermo, const CombustionSettings& burn,
                     std::vector<float>* sources);

// Newtonian cooling T' <- T' exp(-rate dt); returns the heat lost (J, >= 0 for T' >= 0).
double cool(Vortons& v, double dt, const ThermoSettings& thermo);

// The expansion sources' velocity at `at` (m/s), overwritten: only the vortons with q_j != 0 act, so the cost
// is O(burning * targets), parallel over targets.
void expansionVelocity(const Vortons& sources, std::span<const float> strength, std::span<const glm::vec3> at,
                       std::span<glm::vec3> out);

// Totals of the thermal fields: heat content sum rho0 c_p T' V (J), fuel sum rho0 Y V (kg), soot sum S V
// (kg), and the largest T' (K). Double sums in a fixed order (the same for any thread count).
struct ThermoTotals {
  double heat = 0.0, fuel = 0.0, smoke = 0.0, maxTemperature = 0.0;
};
ThermoTotals thermoTotals(const Vortons& v, const ThermoSettings& s);

}  // namespace eddy
