#include "sim/thermo/thermo.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "engine/parallel.h"

namespace eddy {

const Choices<EquationOfState>& equationsOfState() {
  static const Choices<EquationOfState> table("thermo.equation_of_state",
                                              {{"ideal_gas", EquationOfState::IdealGas},
                                               {"linear", EquationOfState::Linear},
                                               {"none", EquationOfState::None}});
  return table;
}

double densityRatio(double t, const ThermoSettings& s) {
  switch (s.state) {
    case EquationOfState::IdealGas: {
      const double absolute = std::max(s.ambientTemperature + t, 1e-3 * s.ambientTemperature);
      return s.ambientTemperature / absolute;
    }
    case EquationOfState::Linear:
      return std::max(1.0 - s.expansionCoefficient * t, 1e-3);
    case EquationOfState::None:
      break;
  }
  return 1.0;
}

float buoyantExcess(float densityExcess, double t, double smoke, const ThermoSettings& s) {
  return float(double(densityExcess) + s.ambientDensity * (densityRatio(t, s) - 1.0) + smoke);
}

ReactionTotals react(Vortons& v, double dt, const ThermoSettings& thermo, const CombustionSettings& burn,
                     std::vector<float>* sources) {
  const std::size_t n = v.size();
  if (sources) sources->assign(n, 0.0f);
  std::fill(v.flame.begin(), v.flame.end(), 0.0f);
  if (!burn.enabled || !(dt > 0.0)) return {};
  const double rho0 = thermo.ambientDensity, cp = thermo.heatCapacity;
  const double rise = burn.heat / cp;  // K per unit of fuel mass fraction burned
  return parallel::reduce(
      0, n, ReactionTotals{},
      [&](std::size_t b, std::size_t e) {
        ReactionTotals t;
        for (std::size_t i = b; i < e; ++i) {
          const double y = v.fuel[i];
          const double absolute = thermo.ambientTemperature + v.temperature[i];
          if (!(y > 0.0) || absolute < burn.ignitionTemperature) continue;
          const double k = burn.activationTemperature > 0.0
                               ? burn.rate * std::exp(-burn.activationTemperature / absolute)
                               : burn.rate;
          const double burned = y * -std::expm1(-k * dt);  // y (1 - e^{-k dt}), exact for frozen T
          if (!(burned > 0.0)) continue;
          const double before = v.temperature[i], fuelBefore = v.fuel[i], smokeBefore = v.smoke[i];
          v.fuel[i] = y - burned;
          v.temperature[i] = before + burned * rise;
          v.smoke[i] = smokeBefore + burn.smokeYield * rho0 * burned;
          const double V = v.volume[i];
          // The totals are what the fields actually changed by, so they account for every rounding.
          t.fuelBurned += rho0 * (fuelBefore - v.fuel[i]) * V;
          t.heatReleased += rho0 * cp * (v.temperature[i] - before) * V;
          t.smokeMade += (v.smoke[i] - smokeBefore) * V;
          ++t.burning;
          v.flame[i] = float(rho0 * burned * burn.heat / dt);
          if (sources && burn.expansion) {
            const double ratio = densityRatio(before, thermo) / densityRatio(v.temperature[i], thermo);
            (*sources)[i] = float(V * std::log(ratio) / dt);
          }
        }
        return t;
      },
      [](const ReactionTotals& a, const ReactionTotals& b) {
        return ReactionTotals{a.fuelBurned + b.fuelBurned, a.heatReleased + b.heatReleased,
                              a.smokeMade + b.smokeMade, a.burning + b.burning};
      });
}

double cool(Vortons& v, double dt, const ThermoSettings& thermo) {
  if (!(thermo.coolingRate > 0.0) || !(dt > 0.0)) return 0.0;
  const double keep = std::exp(-thermo.coolingRate * dt);
  const double c = thermo.ambientDensity * thermo.heatCapacity;
  return parallel::reduce(
      0, v.size(), 0.0,
      [&](std::size_t b, std::size_t e) {
        double lost = 0.0;
        for (std::size_t i = b; i < e; ++i) {
          const double before = v.temperature[i];
          v.temperature[i] = before * keep;
          lost += c * (before - v.temperature[i]) * v.volume[i];
        }
        return lost;
      },
      [](double a, double b) { return a + b; });
}

void expansionVelocity(const Vortons& sources, std::span<const float> strength, std::span<const glm::vec3> at,
                       std::span<glm::vec3> out) {
  // Gather the active sources once: (x, q / 4 pi, delta^2).
  struct Source {
    glm::vec3 x;
    float q, d2;
  };
  std::vector<Source> active;
  for (std::size_t j = 0; j < sources.size(); ++j) {
    if (strength[j] == 0.0f) continue;
    const float d = sources.radius[j];
    active.push_back({sources.position[j], strength[j] * float(0.25 / std::numbers::pi), d * d});
  }
  if (active.empty()) {
    std::fill(out.begin(), out.end(), glm::vec3(0.0f));
    return;
  }
  parallel::forEach(
      0, at.size(),
      [&](std::size_t i) {
        const glm::vec3 p = at[i];
        glm::vec3 u(0.0f);
        for (const Source& s : active) {
          const glm::vec3 r = p - s.x;
          const float r2 = glm::dot(r, r) + s.d2;
          u += r * (s.q / (r2 * std::sqrt(r2)));
        }
        out[i] = u;
      },
      256);
}

ThermoTotals thermoTotals(const Vortons& v, const ThermoSettings& s) {
  const double c = s.ambientDensity * s.heatCapacity;
  return parallel::reduce(
      0, v.size(), ThermoTotals{},
      [&](std::size_t b, std::size_t e) {
        ThermoTotals t;
        for (std::size_t i = b; i < e; ++i) {
          const double V = v.volume[i];
          t.heat += c * v.temperature[i] * V;
          t.fuel += s.ambientDensity * v.fuel[i] * V;
          t.smoke += v.smoke[i] * V;
          t.maxTemperature = std::max(t.maxTemperature, v.temperature[i]);
        }
        return t;
      },
      [](const ThermoTotals& a, const ThermoTotals& b) {
        return ThermoTotals{a.heat + b.heat, a.fuel + b.fuel, a.smoke + b.smoke,
                            std::max(a.maxTemperature, b.maxTemperature)};
      });
}

}  // namespace eddy
