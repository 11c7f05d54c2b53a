// Viscous diffusion by particle strength exchange (PSE, Degond & Mas-Gallic 1989): the Laplacian of a field
// carried by particles is replaced by an integral operator evaluated over neighbours,
//   dq_i/dt = nu / eps^2 * sum_j (q_j - q_i) V_j eta_eps(|x_i - x_j|),   |x_i - x_j| <= cutoff,
// i.e. d(q_i V_i)/dt = nu / eps^2 * sum_j (q_j - q_i) V_i V_j eta_eps: each pair term is antisymmetric, so
// sum_i q_i V_i is conserved exactly up to float round-off.
// Kernel (isotropic, Gaussian): eta_eps(r) = eta(r / eps) / eps^3, eta(z) = C exp(-|z|^2), with
// C = 4 / (pi^{3/2} F(c)). 4 / pi^{3/2} gives the second moment int eta z_1^2 dz = 2 that makes the operator
// the Laplacian to O(eps^2); F(c) = erf(c) - 8/(3 sqrt(pi)) e^{-c^2} (c^3/2 + 3c/4) is the fraction of that
// moment inside the cutoff c = cutoff / eps, so the truncated kernel keeps it exactly (c = 3: F = 0.9971).
//
// Inputs: positions x (m), volumes V (m^3), the carried field q (any unit U: vorticity 1/s, density excess,
// temperature), viscosity/diffusivity nu (m^2/s), kernel width eps (m), and a CellList built over the same x
// (any cell size; CellList::cellSizeFor(pseCutoff(eps)) is the fastest). Output dq/dt (U/s) per particle,
// overwritten. Cost O(N * neighbours), parallel over particles in cell order (gather form: no atomics);
// every particle's sum runs in the cell list's fixed order, so results are bitwise identical for any thread
// count. Allocates an O(N) scratch copy of (q, V) in cell order per call.
//
// Choosing eps: eps >= the particle spacing h = V^{1/3} (particles must overlap; eps = 1..2 h). Stability of
// explicit Euler / RK2 / RK3: dt <= 1 / pseMaxRate(...) always; for near-uniform particles that is about
// eps^2 / (4 nu) (the operator's spectrum lies in [-4 nu / eps^2, 0]; Gershgorin gives the safe factor 2).
#pragma once

#include <span>

#include <glm/vec3.hpp>

#include "sim/neighbors/cell_list.h"

namespace eddy {

inline constexpr float kPseCutoffRatio = 3.0f;  // cutoff = 3 eps: 99.7% of the kernel's second moment

inline float pseCutoff(float epsilon, float cutoffRatio = kPseCutoffRatio) {
  return cutoffRatio * epsilon;
}

// C in eta(z) = C exp(-|z|^2) for a kernel truncated at cutoffRatio (dimensionless).
double pseKernelConstant(float cutoffRatio = kPseCutoffRatio);

void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const glm::vec3> q,
              const CellList& cells, float nu, float epsilon, std::span<glm::vec3> dqdt,
              float cutoffRatio = kPseCutoffRatio);
void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const float> q,
              const CellList& cells, float nu, float epsilon, std::span<float> dqdt,
              float cutoffRatio = kPseCutoffRatio);
// Double-precision fields (the thermal scalars): the pair terms are summed in double, so sum_i q_i V_i
// stays conserved to double round-off of the updates.
void pseRates(std::span<const glm::vec3> x, std::span<const float> volume, std::span<const double> q,
              const CellList& cells, float nu, float epsilon, std::span<double> dqdt,
              float cutoffRatio = kPseCutoffRatio);

// Every field a vorton carries, diffused at once: one neighbour pass evaluates the kernel for all of them
// (each scaled by its own coefficient; a zero coefficient gives zero rates), so extra scalars cost their
// arithmetic, not another neighbour search. Same conservation as the single-field forms.
struct PseCarriedFields {
  std::span<const glm::vec3> vorticity;
  std::span<const float> density;
  std::span<const double> temperature, fuel, smoke;
};
struct PseCarriedRates {
  std::span<glm::vec3> vorticity;
  std::span<float> density;
  std::span<double> temperature, fuel, smoke;
};
struct PseCoefficients {
  float vorticity = 0.0f, density = 0.0f, temperature = 0.0f, fuel = 0.0f, smoke = 0.0f;  // m^2/s
};
void pseRatesCarried(std::span<const glm::vec3> x, std::span<const float> volume, const PseCarriedFields& q,
                     const CellList& cells, const PseCoefficients& nu, float epsilon, PseCarriedRates& out,
                     float cutoffRatio = kPseCutoffRatio);

// max_i nu / eps^2 * sum_{j != i} V_j eta_eps(r_ij) (1/s): explicit Euler, RK2 and RK3 steps of PSE are
// stable for dt <= 1 / pseMaxRate (the operator is symmetric in the V-weighted inner product, so its
// eigenvalues are real, <= 0 and >= -2 * pseMaxRate). Returns 0 for fewer than two particles. Cost as
// pseRates.
float pseMaxRate(std::span<const glm::vec3> x, std::span<const float> volume, const CellList& cells, float nu,
                 float epsilon, float cutoffRatio = kPseCutoffRatio);

}  // namespace eddy
