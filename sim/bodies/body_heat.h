// Conduction between the fluid and bodies held at a temperature (after Gourlay's part 10, which exchanges
// heat between a body and the vortons that touch it; here the exchange is the PSE operator's own wall term,
// so it converges to Fourier conduction with the wall as a Dirichlet boundary).
//
// The diffusion stage's PSE (sim/dynamics/pse.h) approximates kappa laplacian(T) at vorton i by
//   kappa / eps^2 * sum_j (T_j - T_i) V_j eta_eps(x_i - x_j)
// over its neighbours in the fluid. A wall held at T_s is the Dirichlet condition T = T_s, which the method
// of images imposes: each vorton j within the kernel's reach of the surface has an image x~_j = x_j - 2 d_j
// n_j across the tangent plane (d_j its distance, n_j the normal into the fluid) carrying the odd reflection
// 2 T_s - T_j, and the PSE sum runs over the images too. A profile linear through the wall is then left as
// it is (a constant extension T_s inside the solid would not: it conducted 9 % too little heat into a half-
// space in the test below), and the images continue the remesh lattice across the wall when the first layer
// sits half a spacing from it (walls.margin). The bodies are isothermal (a thermostat: their temperature does
// not change); the heat they give the fluid, sum rho0 c_p dT V, is reported per step. The terms join the
// diffusion stage's PSE rates in each of its explicit sub-steps (one operator, within the PSE limit
// 0.125 eps^2 / kappa; applied alone, after the interior diffusion, the image terms overshoot). Only vortons
// exchange heat: a body heats the fluid that vortons carry near it.
//
// Inputs: the vortons (temperature T' above ambient, K), the bodies and the plane with their temperatures
// (K absolute, 0 = adiabatic), kappa (m^2/s, fluid.heat_diffusivity), dt (s); eps is the PSE kernel width,
// the largest core radius. Cost: one distance evaluation per vorton and heated surface, then a neighbour sum
// over the vortons within the cutoff (3 eps) of it; parallel, deterministic for any thread count.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "engine/scene.h"
#include "sim/bodies/bodies.h"
#include "sim/bodies/walls.h"
#include "sim/neighbors/cell_list.h"
#include "sim/vortons.h"

namespace eddy {

// A body's or the plane's "temperature" field: absent = 0 (adiabatic), else in [1, 10^4] K.
double readSurfaceTemperature(FieldReader& r);

// Seeds the fluid next to heated bodies, so that a hot body heats (and starts a plume in) fluid that no
// vorton carried yet: every node of the lattice origin + k h at a distance in [h / 2, 2 h) from a body with
// a temperature that holds no vorton gets one (zero vorticity and scalars, radius h, volume h^3). The
// vortons must sit on that lattice (right after a remesh). Returns the number added. The plane, being
// unbounded, is not seeded: it heats the vortons that come to it.
std::size_t seedHeatedBodies(Vortons& v, std::span<const Body> bodies, float spacing,
                             const glm::vec3& origin);

// The image terms of the heated surfaces for one diffusion step: prepare() finds, for each surface with a
// temperature, the vortons within the cutoff and their images (the vortons do not move during diffusion);
// addRates() adds each such vorton's wall term to `rate` (K/s) at the current temperatures and returns
// sum_i V_i times it (K m^3/s: times rho0 c_p, the heat flow into the fluid, W).
class SurfaceConduction {
 public:
  void prepare(const Vortons& v, std::span<const Body> bodies, const std::optional<Plane>& plane,
               double ambientTemperature, float epsilon);
  bool empty() const { return walls_.empty(); }
  // `perBody`, when not empty (one entry per body given to prepare), also gets each body's share of the sum.
  double addRates(const Vortons& v, double diffusivity, std::span<double> rate,
                  std::span<double> perBody = {});

 private:
  struct Wall {
    double excess = 0.0;       // K above ambient
    std::ptrdiff_t body = -1;  // its index among prepare's bodies; -1 = the plane
    std::vector<std::size_t> near;
    std::vector<glm::vec3> at, image;
    std::vector<double> rate;
    CellList cells;
  };
  std::vector<Wall> walls_;
  float eps_ = 0.0f;
};

}  // namespace eddy
