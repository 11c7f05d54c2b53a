// Fast-multipole treecode for the Biot-Savart velocity and its gradient: O(N) translations plus a direct
// near field, rebuilt every call.
//
// Method. The velocity is the curl of the vector potential psi(x) = sum_j s_j G(x - y_j), s_j = omega_j V_j /
// (4 pi), with G the core's Green's function: Rosenhead-Moore G = (|d|^2 + delta^2)^(-1/2) exactly, so its
// far field keeps the core's slow 1/r^2 convergence (each cell uses its |s|-weighted mean delta^2); Gaussian:
// the singular 1/|d|, used only where every vorton of the cell is >= 5 delta_max away (kernel = 1/r^3 to
// 2e-5).
//  - Sources and targets each get an octree (Morton order, split until a cell holds at most
//    options().leafSize points; when the targets are the sources one tree serves both).
//  - Every source cell carries Cartesian multipole moments of psi about its |s|-weighted centroid to total
//    order P (kOrder); every target cell a Cartesian Taylor (local) expansion of psi about its box centre to
//    order P. Moments: leaves directly, parents by shifting their children's (M2M), in double.
//  - A dual-tree traversal, top down over the target tree, pairs target cell A with source cell B: when
//    rho_A + r_B < theta |z_A - c_B| (rho, r: radii of the spheres about the centres that hold the cells'
//    points; options().theta), B's moments are translated into A's local expansion (M2L); otherwise the
//    larger cell is split, and leaf pairs (or a small B against a leaf A) are summed directly with the
//    selected core. Local expansions are shifted down to children (L2L) and evaluated at the targets (L2P):
//    u = curl psi, the gradient its derivative.
//  - M2L derivatives of G come from the recurrence D^(m)_(n+e_i) = d_i D^(m+1)_n + n_i D^(m+1)_(n-e_i) on the
//    pair's direction scaled to |d|^2 + e^2 = 1 (so no power of the distance overflows float), in SIMD
//    batches of 8 source cells, unrolled at compile time (multipole.h); all expansions live in coordinates
//    scaled by the box of sources and targets.
// Accuracy (measured, docs/benchmarks-velocity.md, 5e4 vortons): relative RMS velocity error against
// `direct` at the default (P = 6, theta = 0.5, leaf 128) 4e-4 on a white-noise blob (a multipole method's
// worst case) and 4e-5 on smooth vorticity; theta 0.8 gives 8e-4 on smooth fields at about a third of the
// cost. Cost: O(N); at the default, time splits about 50/20/30 between the direct near field (~6000
// vortons per target), M2L and the rest (build, traversal, L2P). Deterministic: every sum has a fixed order
// given by the trees (the traversal of each target cell is sequential; SIMD lanes are reduced in a fixed
// order), so 1 and N threads give bitwise identical results. Inputs in SI units as Vortons; outputs m/s and
// 1/s.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "sim/velocity/kernels.h"
#include "sim/velocity/velocity_solver.h"

namespace eddy {

// What the last call did (for benchmarks and the velocity-error diagnostic).
struct TreecodeStats {
  double buildMs = 0, evaluateMs = 0;  // source tree + moments; target tree, traversal, translations, sums
  std::size_t nodes = 0, leaves = 0, depth = 0;  // of the source tree
  double nearPerTarget = 0;                      // mean vortons summed directly per target
  double farPerTarget = 0;  // mean M2L translations per target leaf, counted along its path from the root
};

class TreecodeSolver final : public VelocitySolver {
 public:
  TreecodeSolver();
  ~TreecodeSolver() override;
  const char* name() const override { return "treecode"; }
  void computeVelocity(const Vortons& sources, std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                       std::span<glm::mat3> gradient = {}) override;
  const TreecodeStats& stats() const { return stats_; }

  static constexpr int kOrder = 6;  // total order P of the multipole and local expansions of psi

  struct Node {
    std::uint32_t begin, end;  // range in Morton order
    std::uint32_t firstChild;  // children are contiguous; childCount == 0 for a leaf
    std::uint32_t parent;
    std::uint8_t childCount, level;
  };
  struct Tree {
    std::vector<std::uint64_t> codes;  // sorted Morton codes
    std::vector<std::uint32_t> perm;   // Morton rank -> point index
    std::vector<Node> nodes;           // breadth first; nodes[0] is the root
    std::vector<std::uint32_t> levelStart;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // scratch of the sort
    std::vector<float>
        box;  // per node, scaled: centre (3), radius about it holding its points, half extents (3), pad
  };

 private:
  void buildSources(const Vortons& sources, std::span<const glm::vec3> at);

  kernels::SourceBuffers packed_;  // sources in Morton order, in the direct loops' layout
  Tree src_, tgt_;
  glm::vec3 origin_{0.0f};
  float scale_ = 1.0f;          // expansions use (x - origin_) * scale_
  std::vector<float> moments_;  // per source node: 3 x S, (-1)^|m| y^m / m! (what M2L contracts)
  std::vector<float> srcCell_;  // per source node: centre (3), e^2, radius, delta_max (scaled)
  struct Workspace;
  std::unique_ptr<Workspace> ws_;
  TreecodeStats stats_;
};

}  // namespace eddy
