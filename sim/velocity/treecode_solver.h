// Barnes-Hut treecode for the Biot-Savart velocity and its gradient, O(N log N) per call.
//
// Each call rebuilds an octree over the sources (Morton-ordered, split until a cell holds at most
// options().leafSize vortons) and gives every cell multipole moments about its |strength|-weighted centroid
// c, with s_j = x_j - c and alpha_j = omega_j V_j:  monopole  M = sum alpha_j,  dipole  D = sum alpha_j (x)
// s_j, quadrupole  Q = sum alpha_j (x) s_j (x) s_j. Targets are taken in Morton order in blocks of 64; for a
// block a cell whose vortons lie within radius r of c is used whole when 2 r < theta * d (d: distance from c
// to the block's bounding box; options().theta), otherwise it is opened, down to leaves summed directly with
// the selected core. The far field is the curl of the vector potential's expansion to the quadrupole, and its
// gradient, vectorized over cells:
//   Rosenhead-Moore: the expansion of the regularized Green's function 1/sqrt(|x-y|^2 + delta^2) itself (the
//     cell's |strength|-weighted mean delta^2), so the far field keeps the core's slow 1/r^2 convergence;
//   Gaussian: the singular law, used only where the nearest vortons are >= 5 delta_max away (error < 2e-5).
// Accuracy (measured, see docs/benchmarks-velocity.md): relative RMS velocity error against `direct`
// ~theta^3; the default theta = 0.4 gives a few 1e-4. Deterministic: every target's sum has a fixed order
// given by the tree, so 1 and N threads give bitwise identical results. Inputs in SI units as Vortons;
// outputs m/s, 1/s.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/velocity/kernels.h"
#include "sim/velocity/velocity_solver.h"

namespace eddy {

// What the last call did (for benchmarks and the velocity-error diagnostic).
struct TreecodeStats {
  double buildMs = 0, evaluateMs = 0;
  std::size_t nodes = 0, leaves = 0, depth = 0;
  double nearPerTarget = 0, farPerTarget = 0;  // mean vortons summed directly / cells used whole per target
};

class TreecodeSolver final : public VelocitySolver {
 public:
  const char* name() const override { return "treecode"; }
  void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                       std::span<glm::mat3> gradient = {}) override;
  const TreecodeStats& stats() const { return stats_; }

  // Number of floats per cell in the far-field table (position, regularization, moments, derived terms).
  static constexpr int kCellFields = 40;

 private:
  struct Node {
    std::uint32_t begin, end;  // range in Morton order
    std::uint32_t firstChild;  // children are contiguous; childCount == 0 for a leaf
    std::uint8_t childCount, level;
  };
  void build(const Vortons& sources);
  void order(std::span<const glm::vec3> points, std::vector<std::uint32_t>& perm);

  kernels::SourceBuffers packed_;     // sources in Morton order, in the direct loops' layout
  std::vector<std::uint32_t> perm_;   // Morton rank -> source index
  std::vector<std::uint32_t> tperm_;  // Morton rank -> target index (when targets are not the sources)
  std::vector<std::uint64_t> codes_;  // sorted Morton codes of the sources
  std::vector<Node> nodes_;           // breadth first; nodes_[0] is the root
  std::vector<std::uint32_t> levelStart_;
  std::vector<float> cells_;              // kCellFields floats per node (far-field table)
  std::vector<float> radius_, deltaMax_;  // per node: bound on |x_j - c|, largest core radius
  TreecodeStats stats_;
};

}  // namespace eddy
