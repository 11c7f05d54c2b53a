// The Lambda_{4,2} interpolation kernel (Cottet, Etancelin, Perignon & Picard 2014, "High order
// semi-Lagrangian particle methods for transport equations", ESAIM: M2AN 48:1029): C2, interpolating
// (W(0) = 1, W(integer) = 0), support [-3, 3] lattice spacings, and it reproduces polynomials up to degree
// 3, so remeshing with it conserves strength and its first three moments (as M4' does the first two).
// What it buys is less damping of what the lattice barely resolves: a remesh multiplies a lattice mode of
// wavenumber k, on particles that have moved off the nodes, by a factor whose shortfall from 1 (averaged over
// the offset) is 4.3e-3 for M4' and 4.8e-4 for Lambda_{4,2} at k h = pi / 4, and 2.8e-4 against 1e-5 at
// k h = pi / 8. A thin inviscid ring whose core spans two spacings keeps its energy to 0.34 % over 400 steps
// with it, against 6.8 % with M4' (docs/stability.md).
#pragma once

namespace eddy {

// Weight at lattice offset u (in spacings); the three pieces in Horner form.
template <class T>
constexpr T lambda42(T u) {
  u = u < T(0) ? -u : u;
  if (u < T(1))
    return T(1) + u * u * (T(-5) / T(4) + u * (T(-35) / T(12) + u * (T(21) / T(4) + u * (T(-25) / T(12)))));
  if (u < T(2))
    return T(-4) +
           u * (T(75) / T(4) +
                u * (T(-245) / T(8) + u * (T(545) / T(24) + u * (T(-63) / T(8) + u * (T(25) / T(24))))));
  if (u < T(3))
    return T(18) +
           u * (T(-153) / T(4) +
                u * (T(255) / T(8) + u * (T(-313) / T(24) + u * (T(21) / T(8) + u * (T(-5) / T(24))))));
  return T(0);
}

}  // namespace eddy
