// Remeshing: redistributes vortons onto a cubic lattice with the M4' kernel (Monaghan 1985), tensor product
//   W(x) = M4'(ux) M4'(uy) M4'(uz),  u = (x_p - x_k) / h,
//   M4'(u) = 1 - 5/2 u^2 + 3/2 |u|^3 (|u| < 1),  1/2 (2 - |u|)^2 (1 - |u|) (1 <= |u| < 2),  0 otherwise,
// which reproduces polynomials up to degree 2: sum_k W = 1, sum_k x_k W = x_p, sum_k x_k x_k^T W = x_p x_p^T,
// so total strength sum omega V, its first moments (linear impulse) and second moments are conserved exactly
// (up to round-off and the strength of the lattice particles dropped by the threshold).
// Or, by RemeshSettings::kernel, with the Lambda_{4,2} kernel (engine/lambda42.h: support [-3, 3], C2,
// degree 3), which conserves the third moments too and damps the barely resolved scales about ten times less:
// the one to use where a vortex core spans only a few spacings.
// Each field is carried as its content: node k gets omega_k h^3 = sum_p W omega_p V_p, and likewise density
// excess, temperature, fuel, smoke and flame (content q V; the thermal scalars in double). The thermal
// scalars are then clipped (clipScalars) to [min(0, lowest), highest] of the particles that reach the node,
// so remeshing makes no new extremum of temperature, fuel or soot (M4' overshoots at fronts); restoreMoments
// gives the clipped content back. Output vortons sit on the nodes x_k = origin + k h with radius h and volume
// h^3, and the age averaged over the contributing particles with weights |W| V (so age-based removal keeps
// working). A node is kept when some field exceeds dropThreshold times that field's largest |value| over the
// input (|omega| for vorticity); the rest are dropped.
//
// Inputs: vortons (SI units as in vortons.h), spacing h (m), lattice origin (m). Output: a new Vortons, in
// lattice order (ascending z, y, x), replacing `out`. Cost O(N * 64) (Lambda_{4,2}: 216) plus O(box) for a
// compact particle cloud (dense lattice box) or O(64 N log N) (216) when the cloud is spread far apart
// (sparse node list); parallel and deterministic (identical results for any thread count and for both
// layouts). Buffers are reused.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/ext/vector_double3.hpp>

#include "sim/neighbors/cell_list.h"
#include "engine/m4prime.h"
#include "sim/vortons.h"

namespace eddy {

// The redistribution kernel: M4' (support 4^3 nodes) or Lambda_{4,2} (engine/lambda42.h; 6^3 nodes, a
// third-degree polynomial reproduction that damps under-resolved scales far less).
enum class RemeshKernel { M4Prime, Lambda42 };

struct RemeshSettings {
  float spacing = 0.0f;         // h, m; must be > 0
  glm::vec3 origin{0.0f};       // a lattice node, m
  float dropThreshold = 1e-4f;  // relative to each field's input maximum; 0 keeps every non-zero node
  bool clipScalars = true;      // clip the thermal scalars to their contributors' range (see above)
  RemeshKernel kernel = RemeshKernel::M4Prime;
};

struct RemeshStats {
  std::size_t input = 0;            // vortons in
  std::size_t nodes = 0;            // lattice nodes touched by some kernel
  std::size_t kept = 0;             // vortons out
  glm::dvec3 droppedStrength{0.0};  // sum of omega h^3 over dropped nodes, m^3/s
  double droppedDensity = 0.0;      // sum of density excess h^3 over dropped nodes, kg
};

// Total strength sum omega V, linear impulse 1/2 sum x x omega V and mass excess sum rho' V (double sums,
// m^3/s, m^4/s and kg), and the thermal contents sum T' V (K m^3), sum Y V (m^3) and sum S V (kg).
struct StrengthMoments {
  glm::dvec3 strength{0.0}, impulse{0.0};
  double mass = 0.0;
  double heat = 0.0, fuel = 0.0, smoke = 0.0;
};
StrengthMoments strengthMoments(const Vortons& v);

// Restores `target`'s total strength and linear impulse in `v` after dropping small particles (the remesh
// threshold, the projection's halo) changed them: the dropped particles are mostly the opposite-signed
// fringe of the M4' kernel, so without this the drop biases the impulse (a ring speeds up by the part
// dropped behind it each remesh). The correction is smooth and proportional to each particle's |omega| V:
//   delta(omega_k V_k) = w_k (a + b x (x_k - c)),  w_k = |omega_k| V_k / sum |omega| V,  c = sum w_k x_k,
// with a = the strength deficit and b = J^-1 (2 impulse deficit - c x a), J = sum w_k (|r_k|^2 I - r_k
// r_k^T), r_k = x_k - c, which gives both moments back exactly (to round-off); likewise the mass excess
// deficit is shared in proportion to |rho'_k| V_k, and each thermal content's (heat, fuel, soot) in
// proportion to |q_k| V_k. Each part is a no-op when v has none of its field.
void restoreMoments(Vortons& v, const StrengthMoments& target);

class Remesher {
 public:
  RemeshStats remesh(const Vortons& in, const RemeshSettings& settings, Vortons& out);
  // Forwarded to the internal cell list; tests lower it to force the sparse layout.
  void setMaxDenseCells(std::size_t cells) { cells_.setMaxDenseCells(cells); }

 private:
  CellList cells_;
  std::vector<glm::ivec3> nodes_;
  std::vector<unsigned char> mask_, tmp_;
  std::vector<glm::vec3> omega_;
  std::vector<float> rho_, flame_, age_;
  std::vector<double> temp_, fuel_, smoke_;
  std::vector<unsigned char> keep_;
  std::vector<std::array<double, 18>> axisWeights_;  // per sorted particle: 3 axes x up to 6 nodes
  std::vector<int> cellX_;                           // per sorted particle: its cell's x
};

}  // namespace eddy
