#include "sim/liquid/viscosity.h"

#include <algorithm>
#include <cmath>

#include "engine/parallel.h"
#include "sim/liquid/flip_solver.h"

namespace eddy {
namespace {

struct Dims {
  int n[3];
  std::size_t cell(const int p[3]) const {
    return std::size_t(p[0]) +
           std::size_t(n[0]) * (std::size_t(p[1]) + std::size_t(n[1]) * std::size_t(p[2]));
  }
  // Faces of axis a: one more along a.
  std::size_t face(int a, const int p[3]) const {
    const std::size_t fx = std::size_t(n[0] + (a == 0)), fy = std::size_t(n[1] + (a == 1));
    return std::size_t(p[0]) + fx * (std::size_t(p[1]) + fy * std::size_t(p[2]));
  }
  std::size_t faceStride(int a, int b) const {  // between faces of axis a one apart along b
    if (b == 0) return 1;
    const std::size_t fx = std::size_t(n[0] + (a == 0));
    return b == 1 ? fx : fx * std::size_t(n[1] + (a == 1));
  }
  std::size_t faces(int a) const {
    return std::size_t(n[0] + (a == 0)) * std::size_t(n[1] + (a == 1)) * std::size_t(n[2] + (a == 2));
  }
  // Edges are stored on the corner lattice, (nx+1)(ny+1)(nz+1) of each kind.
  std::size_t corner(const int p[3]) const {
    return std::size_t(p[0]) +
           std::size_t(n[0] + 1) * (std::size_t(p[1]) + std::size_t(n[1] + 1) * std::size_t(p[2]));
  }
  std::size_t cornerStride(int b) const {
    return b == 0 ? 1 : b == 1 ? std::size_t(n[0] + 1) : std::size_t(n[0] + 1) * std::size_t(n[1] + 1);
  }
  std::size_t corners() const {
    return std::size_t(n[0] + 1) * std::size_t(n[1] + 1) * std::size_t(n[2] + 1);
  }
};

Dims dimsOf(const LiquidDomain& d) {
  return Dims{{d.nx, d.ny, d.nz}};
}

float liquidFraction(float phi, float h) {
  return std::clamp(0.5f - phi / h, 0.0f, 1.0f);
}

constexpr std::size_t kGrain = 2048;

}  // namespace

template <typename Keep>
void ViscositySolver::collect(const int lo[3], const int hi[3], Keep&& keep, std::vector<Point>& out) {
  out.clear();
  if (hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]) return;
  slabs_.resize(std::size_t(hi[2] - lo[2]));
  parallel::forEach(std::size_t(lo[2]), std::size_t(hi[2]), [&](std::size_t kk) {
    std::vector<Point>& slab = slabs_[kk - std::size_t(lo[2])];
    slab.clear();
    Point q{{0, 0, int(kk)}};
    for (q.p[1] = lo[1]; q.p[1] < hi[1]; ++q.p[1])
      for (q.p[0] = lo[0]; q.p[0] < hi[0]; ++q.p[0])
        if (keep(q.p)) slab.push_back(q);
  });
  for (const std::vector<Point>& slab : slabs_) out.insert(out.end(), slab.begin(), slab.end());
}

template <typename F>
double ViscositySolver::reduce(F&& f) const {
  return parallel::reduce(
      std::size_t(0), x_.size(), 0.0,
      [&](std::size_t b, std::size_t e) {
        double s = 0.0;
        for (std::size_t i = b; i < e; ++i) s += f(i);
        return s;
      },
      [](double a, double b) { return a + b; }, 8192);
}

void ViscositySolver::apply(const std::vector<float> (&x)[3], std::vector<float>& y, float nuDt,
                            bool massTerm) {
  const Dims D = dimsOf(*d_);
  const float inv = 1.0f / d_->h;
  // The weighted strains: w D_aa at the cell centres, w D_ab on the edges along the third axis.
  parallel::forRange(
      0, cells_.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const int* p = cells_[i].p;
          const std::size_t c = D.cell(p);
          for (int a = 0; a < 3; ++a) {
            const std::size_t f = D.face(a, p);
            strainCell_[a][c] = cellWeight_[i] * (x[a][f + D.faceStride(a, a)] - x[a][f]) * inv;
          }
        }
      },
      kGrain);
  for (int e = 0; e < 3; ++e) {
    const int a = (e + 1) % 3, b = (e + 2) % 3;
    parallel::forRange(
        0, edges_[e].size(),
        [&](std::size_t lo, std::size_t hi) {
          for (std::size_t i = lo; i < hi; ++i) {
            const int* p = edges_[e][i].p;
            // The two faces of axis a either side of the edge along b, and of axis b along a. On a
            // no-slip wall the missing one is the wall's mirror image of the other (-u: zero at the wall).
            auto difference = [&](int c, int across) {
              const std::vector<float>& v = x[c];
              if (p[across] == 0) return 2.0f * v[D.face(c, p)];
              int lower[3] = {p[0], p[1], p[2]};
              --lower[across];
              if (p[across] == D.n[across]) return -2.0f * v[D.face(c, lower)];
              return v[D.face(c, p)] - v[D.face(c, lower)];
            };
            strainEdge_[e][D.corner(p)] =
                edgeWeight_[e][i] * 0.5f * (difference(a, b) + difference(b, a)) * inv;
          }
        },
        kGrain);
  }
  // Each face: its mass term and the divergence of the weighted stress, -2/h [S_aa(p) - S_aa(p - e_a) +
  // sum_b S_ab(p + e_b) - S_ab(p)].
  for (int a = 0; a < 3; ++a) {
    const std::size_t offset = faceOffset_[a];
    parallel::forRange(
        0, faces_[a].size(),
        [&](std::size_t lo, std::size_t hi) {
          for (std::size_t i = lo; i < hi; ++i) {
            const int* p = faces_[a][i].p;
            const std::size_t c = D.cell(p), corner = D.corner(p);
            const std::size_t cellStride = a == 0   ? 1
                                           : a == 1 ? std::size_t(D.n[0])
                                                    : std::size_t(D.n[0]) * D.n[1];
            float div = strainCell_[a][c] - strainCell_[a][c - cellStride];
            for (int b = 0; b < 3; ++b) {
              if (b == a) continue;
              const std::vector<float>& s = strainEdge_[3 - a - b];
              // An edge on a no-slip wall holds this face twice (itself and its mirror image).
              const float below = p[b] == 0 ? 2.0f : 1.0f, above = p[b] + 1 == D.n[b] ? 2.0f : 1.0f;
              div += above * s[corner + D.cornerStride(b)] - below * s[corner];
            }
            const std::size_t k = offset + i;
            y[k] = (massTerm ? mass_[k] * x[a][D.face(a, p)] : 0.0f) - nuDt * 2.0f * inv * div;
          }
        },
        kGrain);
  }
}

ViscositySolver::Result ViscositySolver::solve(const LiquidDomain& d, std::span<const float> phi,
                                               std::span<const float> cellOpen,
                                               const std::vector<float> (&open)[3],
                                               std::vector<float> (&vel)[3], float nuDt, double tolerance,
                                               int maxIterations) {
  Result result;
  if (!(nuDt > 0.0f)) return result;
  d_ = &d;
  const Dims D = dimsOf(d);
  const float h = d.h, band = 2.0f * h;
  // The lattice arrays, zero outside a solve (resized, and so cleared, only when the box changes).
  for (int a = 0; a < 3; ++a) {
    if (strainCell_[a].size() != d.cells()) strainCell_[a].assign(d.cells(), 0.0f);
    if (strainEdge_[a].size() != D.corners()) strainEdge_[a].assign(D.corners(), 0.0f);
    if (p_[a].size() != D.faces(a)) p_[a].assign(D.faces(a), 0.0f);
  }
  // Weighted cells: the liquid fraction of each, times its open part.
  {
    const int lo[3] = {0, 0, 0}, hi[3] = {D.n[0], D.n[1], D.n[2]};
    collect(
        lo, hi, [&](const int p[3]) { return phi[D.cell(p)] < 0.5f * h && cellOpen[D.cell(p)] > 0.0f; },
        cells_);
    cellWeight_.resize(cells_.size());
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      const std::size_t c = D.cell(cells_[i].p);
      cellWeight_[i] = liquidFraction(phi[c], h) * cellOpen[c];
    }
  }
  // Weighted edges. An edge's weight is the liquid fraction at its mean distance over its four cells, times
  // their least open part. Free-slip walls: only interior edges (those on the box's faces carry no stress).
  // No-slip walls: those on the box's faces too, over the cells they have, and at half weight per wall they
  // lie on (half their control volume is in the box).
  for (int e = 0; e < 3; ++e) {
    const int a = (e + 1) % 3, b = (e + 2) % 3;
    const int inset = noSlip_ ? 0 : 1;
    int lo[3], hi[3];
    lo[e] = 0;
    hi[e] = D.n[e];
    lo[a] = inset;
    hi[a] = D.n[a] + 1 - inset;
    lo[b] = inset;
    hi[b] = D.n[b] + 1 - inset;
    auto weight = [&](const int p[3]) {
      float sum = 0.0f, openMin = 1.0f;
      int count = 0;
      for (int da = 0; da < 2; ++da)
        for (int db = 0; db < 2; ++db) {
          int q[3] = {p[0], p[1], p[2]};
          q[a] -= da;
          q[b] -= db;
          if (q[a] < 0 || q[a] >= D.n[a] || q[b] < 0 || q[b] >= D.n[b]) continue;
          const std::size_t c = D.cell(q);
          sum += phi[c];
          openMin = std::min(openMin, cellOpen[c]);
          ++count;
        }
      const float walls = float((p[a] == 0 || p[a] == D.n[a]) + (p[b] == 0 || p[b] == D.n[b]));
      return liquidFraction(sum / float(count), h) * openMin * std::pow(0.5f, walls);
    };
    collect(
        lo, hi, [&](const int p[3]) { return weight(p) > 0.0f; }, edges_[e]);
    edgeWeight_[e].resize(edges_[e].size());
    for (std::size_t i = 0; i < edges_[e].size(); ++i) edgeWeight_[e][i] = weight(edges_[e][i].p);
  }
  // Active faces: open, inside the box, within the band around the liquid. Their mass is the liquid
  // fraction of the face's control volume, kept above a floor so that faces just outside the surface stay
  // unknowns: the strain of the cells and edges they share with the liquid sets them (the free surface's
  // natural condition). The walls are at rest: their normal velocity is zero in u*.
  constexpr float kMassFloor = 1e-2f;
  std::size_t total = 0;
  for (int a = 0; a < 3; ++a) {
    int lo[3] = {0, 0, 0}, hi[3] = {D.n[0], D.n[1], D.n[2]};
    lo[a] = 1;
    collect(
        lo, hi,
        [&](const int p[3]) {
          const std::size_t f = D.face(a, p);
          if (!(open[a][f] > 0.0f)) return false;
          int lower[3] = {p[0], p[1], p[2]};
          --lower[a];
          return std::min(phi[D.cell(lower)], phi[D.cell(p)]) <= band;
        },
        faces_[a]);
    faceOffset_[a] = total;
    total += faces_[a].size();
    parallel::forEach(0, std::size_t(D.n[2] + (a == 2)), [&](std::size_t kk) {
      int p[3] = {0, 0, int(kk)};
      for (p[1] = 0; p[1] < D.n[1] + (a == 1); ++p[1])
        for (p[0] = 0; p[0] < D.n[0] + (a == 0); ++p[0]) {
          const std::size_t f = D.face(a, p);
          if (p[a] == 0 || p[a] == D.n[a] || !(open[a][f] > 0.0f)) vel[a][f] = 0.0f;
        }
    });
  }
  faceOffset_[3] = total;
  for (std::vector<float>* v : {&mass_, &diag_, &r_, &z_, &q_, &x_, &dir_}) v->assign(total, 0.0f);
  for (std::size_t i = 0; i < cells_.size(); ++i) strainCell_[0][D.cell(cells_[i].p)] = cellWeight_[i];
  for (int e = 0; e < 3; ++e)
    for (std::size_t i = 0; i < edges_[e].size(); ++i)
      strainEdge_[e][D.corner(edges_[e][i].p)] = edgeWeight_[e][i];
  for (int a = 0; a < 3; ++a) {
    const std::size_t cellStride = a == 0 ? 1 : a == 1 ? std::size_t(D.n[0]) : std::size_t(D.n[0]) * D.n[1];
    parallel::forRange(0, faces_[a].size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t i = lo; i < hi; ++i) {
        const int* p = faces_[a][i].p;
        const std::size_t c1 = D.cell(p), c0 = c1 - cellStride, f = D.face(a, p), corner = D.corner(p);
        const std::size_t k = faceOffset_[a] + i;
        mass_[k] = std::max(liquidFraction(0.5f * (phi[c0] + phi[c1]), h) * open[a][f], kMassFloor);
        // The diagonal of K: 2 / h^2 per weighted cell, 1 / h^2 per weighted edge, 4 / h^2 per edge on a
        // no-slip wall, which holds the face and its mirror (the weights sit in the strain arrays for now).
        float w = 2.0f * (strainCell_[0][c0] + strainCell_[0][c1]);
        for (int b = 0; b < 3; ++b) {
          if (b == a) continue;
          const std::vector<float>& s = strainEdge_[3 - a - b];
          const float below = p[b] == 0 ? 4.0f : 1.0f, above = p[b] + 1 == D.n[b] ? 4.0f : 1.0f;
          w += below * s[corner] + above * s[corner + D.cornerStride(b)];
        }
        diag_[k] = mass_[k] + nuDt * w / (h * h);
      }
    });
  }
  for (std::size_t i = 0; i < cells_.size(); ++i) strainCell_[0][D.cell(cells_[i].p)] = 0.0f;
  for (int e = 0; e < 3; ++e)
    for (std::size_t i = 0; i < edges_[e].size(); ++i) strainEdge_[e][D.corner(edges_[e][i].p)] = 0.0f;

  // The change x = u - u* solves (M + nuDt K) x = -nuDt K u*, by Jacobi-preconditioned conjugate gradients
  // (dir_ the search direction, q_ the operator times it).
  auto each = [&](auto&& f) {
    parallel::forRange(
        0, total,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) f(k);
        },
        kGrain);
  };
  auto maxResidual = [&] {
    return parallel::reduce(
        std::size_t(0), total, 0.0,
        [&](std::size_t b, std::size_t e) {
          double m = 0.0;
          for (std::size_t k = b; k < e; ++k) m = std::max(m, double(std::abs(r_[k])));
          return m;
        },
        [](double x, double y) { return std::max(x, y); }, 8192);
  };
  auto scatter = [&] {  // the direction onto the lattice, where the operator reads it
    for (int a = 0; a < 3; ++a)
      parallel::forRange(0, faces_[a].size(), [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) p_[a][D.face(a, faces_[a][i].p)] = dir_[faceOffset_[a] + i];
      });
  };
  apply(vel, r_, nuDt, false);
  each([&](std::size_t k) { r_[k] = -r_[k]; });
  const double scale = maxResidual();
  if (scale > 0.0) {
    each([&](std::size_t k) { dir_[k] = z_[k] = r_[k] / diag_[k]; });
    scatter();
    double rho = reduce([&](std::size_t k) { return double(r_[k]) * z_[k]; });
    for (int it = 1; it <= maxIterations; ++it) {
      apply(p_, q_, nuDt, true);
      const double denom = reduce([&](std::size_t k) { return double(dir_[k]) * q_[k]; });
      if (!(denom > 0.0)) break;
      const float alpha = float(rho / denom);
      each([&](std::size_t k) {
        x_[k] += alpha * dir_[k];
        r_[k] -= alpha * q_[k];
      });
      result.iterations = it;
      result.residual = maxResidual() / scale;
      if (result.residual <= tolerance) break;
      each([&](std::size_t k) { z_[k] = r_[k] / diag_[k]; });
      const double rhoNew = reduce([&](std::size_t k) { return double(r_[k]) * z_[k]; });
      const float beta = float(rhoNew / rho);
      rho = rhoNew;
      each([&](std::size_t k) { dir_[k] = z_[k] + beta * dir_[k]; });
      scatter();
    }
  }
  // The update, and the lattice arrays back to zero.
  for (int a = 0; a < 3; ++a)
    for (std::size_t i = 0; i < faces_[a].size(); ++i) {
      const std::size_t f = D.face(a, faces_[a][i].p);
      vel[a][f] += x_[faceOffset_[a] + i];
      p_[a][f] = 0.0f;
    }
  for (int a = 0; a < 3; ++a)
    for (const Point& c : cells_) strainCell_[a][D.cell(c.p)] = 0.0f;
  for (int e = 0; e < 3; ++e)
    for (const Point& c : edges_[e]) strainEdge_[e][D.corner(c.p)] = 0.0f;
  return result;
}

}  // namespace eddy
