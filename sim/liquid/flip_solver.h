// A free-surface liquid on a staggered (MAC) grid, carried by particles: FLIP/PIC (Zhu & Bridson 2005) with
// a pressure projection restricted to the liquid. The air is a void at constant pressure (a one-phase free
// surface, docs/liquid.md says why); where the liquid is comes from the frame's signed distance field
// (negative in the liquid), which also gives the free surface's sub-cell position for the ghost-fluid
// pressure condition (Gibou et al. 2002; Enright, Nguyen, Gibou & Fedkiw 2003) and its curvature for
// surface tension, a pressure jump p = sigma * kappa across the surface. Solids (the domain's box, the
// scene's bodies) enter through the fraction of each cell face that is open to the liquid (Batty, Bertails &
// Bridson 2007), so curved containers are not staircases; their walls are free-slip.
//
// One step: particles -> grid (trilinear weights), gravity, viscosity (viscosity.h; when on), projection
// (pressure by MIC(0)-preconditioned conjugate gradients), extrapolation of the velocity a few cells past the
// liquid (tangent to the bodies inside them), grid -> particles (FLIP blended with PIC, all PIC next to a
// body), second-order advection through the projected field with the particles kept out of the solids, and a
// density relaxation that moves bunched particles apart. docs/liquid.md gives each step and why it is there.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/profiler.h"
#include "engine/uniform_grid.h"
#include "sim/liquid/flip_stats.h"
#include "sim/liquid/viscosity.h"

namespace eddy {

// The liquid's box of cells: cell (i, j, k) spans min + h * [i, i+1] x [j, j+1] x [k, k+1]. The box's faces
// are solid walls.
struct LiquidDomain {
  glm::vec3 min{0.0f};
  float h = 0.05f;  // m
  int nx = 1, ny = 1, nz = 1;
  glm::vec3 max() const { return min + h * glm::vec3(float(nx), float(ny), float(nz)); }
  glm::vec3 cellCentre(int i, int j, int k) const {
    return min + h * glm::vec3(float(i) + 0.5f, float(j) + 0.5f, float(k) + 0.5f);
  }
  std::size_t cells() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
};

struct FlipSettings {
  float density = 1000.0f;      // kg/m^3, the liquid's
  float surfaceTension = 0.0f;  // N/m
  float flipRatio = 0.97f;      // 1 = pure FLIP, 0 = pure PIC
  glm::vec3 gravity{0.0f, -9.81f, 0.0f};
  double tolerance = 1e-6;  // the pressure solve's residual, relative to its right-hand side (max norm)
  int maxIterations = 500;
  // Drives the liquid's volume back to its target: a divergence of rate * (V - V0) / V0 in the liquid's
  // cells, 1/s; 0 = off.
  float volumeRate = 0.0f;
  int curvatureSmoothing = 2;  // binomial filter passes over the SDF before its curvature is taken
  // Fraction of the particles' bunching undone each step by moving them apart (0 = off, 1 = all of it).
  float densityRelaxation = 1.0f;
  // Kinematic viscosity nu (m^2/s), one implicit step of the viscous stress before the projection
  // (viscosity.h); 0 = inviscid.
  float viscosity = 0.0f;
  // With a viscosity, the box's walls hold the tangential velocity at zero (no slip) instead of free slip.
  bool noSlip = false;
  // The affine particle-in-cell transfer (APIC; Jiang et al. 2015) in place of the FLIP/PIC blend: each
  // particle carries its velocity's gradient C, gives the grid u_p + C (x_f - x_p), and takes back the
  // interpolated velocity and its gradient. Rotation and shear survive the round trip (PIC damps them) and
  // no grid-scale noise accumulates (FLIP's does); flipRatio is not used.
  bool affine = false;
};

class FlipSolver {
 public:
  // Sets the box and samples the solids' signed distance (positive in the liquid's space, negative in a
  // solid) at the cell corners; `solid` is called for corners of the box only. Rebuilds the open fractions.
  // `solidVelocity`, when given, is the velocity of the solids' material at a point (a moving body's; the
  // box's walls are at rest): the liquid then meets it with u . n = U_solid . n (Batty, Bertails & Bridson
  // 2007). Call again after the solids move.
  using SolidVelocity = std::function<glm::vec3(const glm::vec3&)>;
  void setDomain(const LiquidDomain& domain, const std::function<float(const glm::vec3&)>& solid,
                 SolidVelocity solidVelocity = {});
  const LiquidDomain& domain() const { return domain_; }

  // Advances the particles (positions x, velocities u, volumes vol; vorticity `omega` is written: the curl
  // of the projected field at each particle) by dt. `surface` is the liquid's signed distance (negative
  // inside) on any grid that covers the box; `targetVolume` (m^3) is what the volume correction aims at
  // (0: none) and `volume` the liquid's present volume. With s.affine, `affine` holds each particle's C
  // (column b = du/dx_b; read and written), else it is not used. Profiler rows: transfer (particles to grid
  // and back), pressure (classification, curvature, the projection, extrapolation), advect.
  FlipStats step(std::span<glm::vec3> x, std::span<glm::vec3> u, std::span<glm::mat3> affine,
                 std::span<const float> vol, std::span<glm::vec3> omega, const UniformGrid<float>& surface,
                 double targetVolume, double volume, float dt, const FlipSettings& s, Profiler& profiler);

  // The largest stable step at the particles' speeds: dt <= cfl * h / (max|u| + sqrt(h |g|)), and with
  // surface tension the capillary limit dt <= sqrt(rho h^3 / (2 pi sigma)) (Brackbill, Kothe & Zemach 1992,
  // with the void's density zero in their mean density).
  double stableStep(std::span<const glm::vec3> u, double cfl, const FlipSettings& s) const;

  // The liquid's pressure on the bodies that `owner` picks (it maps a point to a body index, or -1 for the
  // box and the solids not counted), from each step's projection: per body the force (N) and its moment
  // about the world origin (N m). Each liquid cell's pressure acts on the solid surface inside it, whose
  // area vector is minus the sum of the cell's open face areas (the divergence theorem on its liquid part).
  struct SolidLoad {
    glm::dvec3 force{0.0}, moment{0.0};
  };
  void setLoadOwner(std::function<int(const glm::vec3&)> owner, int count);
  const std::vector<SolidLoad>& loads() const { return loads_; }

  // The solids' signed distance at x, trilinear from the corner samples (m).
  float solidDistance(const glm::vec3& x) const;
  // Moves the particles out of the solids as advection does (after the solids moved between steps).
  void keepOutOfSolids(std::span<glm::vec3> x, std::span<glm::vec3> u) const;
  // The bodies' alone (without the box's walls).
  float bodyDistance(const glm::vec3& x) const;

 private:
  std::size_t cell(int i, int j, int k) const {
    return std::size_t(i) +
           std::size_t(domain_.nx) * (std::size_t(j) + std::size_t(domain_.ny) * std::size_t(k));
  }
  void particlesToGrid(std::span<const glm::vec3> x, std::span<const glm::vec3> u,
                       std::span<const glm::mat3> affine);
  void sortBySlab(std::span<const glm::vec3> x);
  void computeCurl();
  glm::vec3 sampleCells(const std::vector<glm::vec3>& field, const glm::vec3& x) const;
  template <typename F>
  void forSlabs(F&& f) const;
  void classify(const UniformGrid<float>& surface, std::span<const glm::vec3> x, std::span<const float> vol);
  void depositVolume(std::span<const glm::vec3> x, std::span<const float> vol);
  void curvature(const FlipSettings& s);
  void project(float dt, const FlipSettings& s, double divergence, FlipStats& stats);
  void extrapolate(int component, std::vector<float>& field, std::vector<char>& valid, int layers);
  float sample(int component, const std::vector<float>& field, const glm::vec3& x) const;
  // The same interpolation of two fields of one component at once (one stencil).
  glm::vec2 samplePair(int component, const std::vector<float>& f0, const std::vector<float>& f1,
                       const glm::vec3& x) const;
  // The gradient of that trilinear interpolant at x (1/s for a velocity).
  glm::vec3 sampleGradient(int component, const std::vector<float>& field, const glm::vec3& x) const;
  glm::vec3 velocity(const std::vector<float>* field, const glm::vec3& x) const;
  void constrainToSolids();
  void advect(std::span<glm::vec3> x, std::span<glm::vec3> u, float dt) const;
  // x moved out of the solids and into the box (free slip: u loses its component into a wall, relative to
  // the wall's own velocity).
  glm::vec3 keepOut(glm::vec3 x, glm::vec3& u) const;
  void relaxDensity(std::span<glm::vec3> x, std::span<glm::vec3> u, std::span<const float> vol,
                    const FlipSettings& s, FlipStats& stats);
  int solve(const std::vector<double>& b, std::vector<double>& x, const FlipSettings& s, double& residual);
  // The unknowns in blocks of kBlock^3 cells, each block's rows ascending, and the blocks by wavefront
  // (bi + bj + bk). A triangular sweep of the rows in order (each row reads its minus neighbours' values,
  // or its plus neighbours' backwards) is then the same sweep wavefront by wavefront, the blocks of one
  // wavefront in parallel: the same arithmetic, so the same bits, at any thread count.
  void buildWavefronts();
  template <typename F>
  void sweep(bool backward, F&& row) const;

  LiquidDomain domain_;
  ViscositySolver viscositySolver_;
  std::vector<float> corner_;   // solid distance at the (nx+1)(ny+1)(nz+1) corners
  std::vector<float> open_[3];  // per face of each axis: the fraction open to the liquid
  std::vector<float> vel_[3];   // face velocities after the projection
  std::vector<float> flux_[3];  // open_, less the faces between liquid and a body's empty cell (this step)
  std::vector<float> solidCentre_;  // the bodies' signed distance at the cell centres
  std::vector<float> cellOpen_;     // each cell's open part (fraction of its volume)
  bool hasBodies_ = false;          // the bodies' signed distance at the cell centres
  SolidVelocity solidVelocity_;     // empty: every solid at rest
  std::function<int(const glm::vec3&)> loadOwner_;
  std::vector<SolidLoad> loads_;
  void computeLoads(float dt, const FlipSettings& s);
  std::vector<float> solidVel_[3];  // per face near a body: the solid's velocity component along the axis
  std::vector<float> snapshot_[3];  // vel_ before constrainToSolids
  std::vector<float> old_[3];       // as transferred from the particles (FLIP's reference)
  std::vector<float> weight_[3];    // transfer weights
  std::vector<char> valid_[3];      // faces whose value is known (before extrapolation)
  std::vector<std::size_t> extrapolationFront_, extrapolationNext_;  // extrapolate's fronts of faces
  std::vector<float> extrapolationValue_;
  std::vector<std::vector<std::size_t>> extrapolationPlanes_;
  std::vector<float> phi_;                                 // the liquid's signed distance at cell centres
  std::vector<float> kappa_;                               // curvature at cell centres (1/m)
  std::vector<float> smooth_, smoothTmp_;                  // the smoothed SDF the curvature is taken from
  std::vector<float> pressure_;                            // p dt / (rho h), m/s
  std::vector<std::int32_t> row_;                          // liquid cell -> unknown, or -1
  std::array<std::vector<std::int32_t>, 3> minus_, plus_;  // an unknown's neighbours' unknowns, or -1
  std::vector<float> fill_;                            // particle volume deposited at each cell centre (m^3)
  std::vector<glm::vec3> curl_;                        // the projected field's curl at the cell centres (1/s)
  std::vector<int> slabOf_;                            // each particle's z-slab of cells
  std::vector<std::uint32_t> slabStart_, order_;       // the particles sorted by slab
  std::vector<std::size_t> cells_;                     // unknown -> cell
  std::vector<std::uint32_t> blockRows_, blockStart_;  // rows by block: block b's are [start[b], start[b+1])
  std::vector<std::vector<std::uint32_t>> wavefronts_;  // the blocks holding rows, by wavefront
  std::vector<double> diag_, rhs_, precon_, r_, z_, s_, q_, as_, solution_;
  std::vector<float> off_[3];  // -A between an unknown and its + neighbour along each axis
};

}  // namespace eddy
