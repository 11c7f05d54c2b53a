// The liquid's viscosity on the MAC grid: one backward-Euler step of the viscous stress, solved by the
// variational method of Batty & Bridson (2008, "Accurate viscous free surfaces for buckling, coiling, and
// rotating liquids"). The new face velocities u minimise
//
//   1/2 sum_faces m_f (u - u*)^2  +  nu dt sum_cells,edges w (D(u) : D(u))
//
// with D = (grad u + grad u^T) / 2 on the staggered grid (its diagonal at the cell centres, its off-diagonal
// terms at the cell edges), each term weighted by the liquid fraction of its control volume. Integrating
// the strain over the liquid alone is what gives the free surface its traction-free condition without a
// boundary term, and why an irrotational wave, whose Laplacian is zero, still loses the energy 2 mu int D:D
// (Lamb's damping). The box's walls are free-slip (no stress) or no-slip (setNoSlip: the tangential
// velocity is zero there, through the wall's mirror image); bodies' walls are free-slip. The system is
// symmetric positive definite; it is solved by Jacobi-preconditioned conjugate gradients, matrix-free, so it
// is stable at any viscosity and step.
#pragma once

#include <span>
#include <vector>

namespace eddy {

struct LiquidDomain;

class ViscositySolver {
 public:
  struct Result {
    int iterations = 0;
    double residual = 0.0;  // max-norm residual relative to the right-hand side's
  };

  // Replaces the face velocities vel[0..2] (sized as the solver's faces: (nx+1) ny nz, nx (ny+1) nz,
  // nx ny (nz+1)) with their viscous update over nuDt = nu * dt (m^2). `phi` is the liquid's signed distance
  // at the cell centres (negative inside), `cellOpen` each cell's open fraction and `open` each face's (0 for
  // a wall). Only faces within two cells of the liquid change.
  Result solve(const LiquidDomain& d, std::span<const float> phi, std::span<const float> cellOpen,
               const std::vector<float> (&open)[3], std::vector<float> (&vel)[3], float nuDt,
               double tolerance, int maxIterations);

  // The box's walls hold the liquid's tangential velocity at zero (the default is free slip).
  void setNoSlip(bool noSlip) { noSlip_ = noSlip; }

 private:
  struct Point {
    int p[3];
  };
  // The lattice points lo <= p < hi where keep(p), in lattice order (the same list at any thread count).
  template <typename Keep>
  void collect(const int lo[3], const int hi[3], Keep&& keep, std::vector<Point>& out);
  // y = (M + nuDt K) x on the active faces (y in their order), or nuDt K x without the mass term; K is the
  // stress operator (the gradient of the weighted strain energy). x is read on every face: zero off the
  // active ones, except for the right-hand side's u*.
  void apply(const std::vector<float> (&x)[3], std::vector<float>& y, float nuDt, bool massTerm);
  template <typename F>
  double reduce(F&& f) const;

  const LiquidDomain* d_ = nullptr;
  bool noSlip_ = false;
  std::vector<Point> cells_, edges_[3], faces_[3];  // weighted cells, edges along each axis, active faces
  std::vector<float> cellWeight_, edgeWeight_[3];   // per entry of cells_, edges_
  std::size_t faceOffset_[4] = {0, 0, 0, 0};  // faces_[a] is entries faceOffset_[a].. of the vectors below
  std::vector<float> mass_, diag_, r_, z_, q_, x_, dir_;
  // On the whole lattice, zero except while a solve runs: the strains, and the search direction.
  std::vector<float> strainCell_[3], strainEdge_[3], p_[3];
  std::vector<std::vector<Point>> slabs_;
};

}  // namespace eddy
