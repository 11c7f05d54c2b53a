#include "sim/bodies/body_system.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

constexpr double kFourPi = 4.0 * 3.14159265358979323846;

// Velocity of a unit source (1 m^3/s) at y, seen at x, with core eps.
inline glm::dvec3 sourceKernel(const glm::dvec3& x, const glm::dvec3& y, double eps) {
  const glm::dvec3 r = x - y;
  const double s = glm::dot(r, r) + eps * eps;
  return r / (kFourPi * s * std::sqrt(s));
}

// Solves the symmetric positive definite system A x = b in place (A is n x n, row-major, overwritten by its
// Cholesky factor); b holds `columns` right-hand sides, column-major with stride n.
void choleskySolve(std::vector<double>& a, std::size_t n, std::vector<double>& b, std::size_t columns) {
  for (std::size_t j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (std::size_t k = 0; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0.0)) throw std::runtime_error("body boundary fit: the normal matrix is not positive definite");
    d = std::sqrt(d);
    a[j * n + j] = d;
    parallel::forEach(
        j + 1, n,
        [&](std::size_t i) {
          double s = a[i * n + j];
          for (std::size_t k = 0; k < j; ++k) s -= a[i * n + k] * a[j * n + k];
          a[i * n + j] = s / d;
        },
        64);
  }
  parallel::forEach(
      0, columns,
      [&](std::size_t c) {
        double* x = b.data() + c * n;
        for (std::size_t i = 0; i < n; ++i) {
          double s = x[i];
          for (std::size_t k = 0; k < i; ++k) s -= a[i * n + k] * x[k];
          x[i] = s / a[i * n + i];
        }
        for (std::size_t i = n; i-- > 0;) {
          double s = x[i];
          for (std::size_t k = i + 1; k < n; ++k) s -= a[k * n + i] * x[k];
          x[i] = s / a[i * n + i];
        }
      },
      8);
}

}  // namespace

void BodyBoundary::build(const ShapeGeometry& shape, float spacing, const std::string& name) {
  collocation = sampleSurface(shape, spacing);
  if (collocation.size() < 12) {
    throw InputError("body '" + name + "': the surface yields " + std::to_string(collocation.size()) +
                     " collocation points at a panel spacing of " + std::to_string(spacing) +
                     " m; it is too small for this spacing (lower walls.panel_spacing)");
  }
  // Sources: the surface sampled 1.5 times coarser, each moved inward by 1.5 source spacings, or less where
  // the solid is thinner (a container's wall), so that it stays well inside the solid.
  const float sourceSpacing = 1.5f * spacing;
  const std::vector<SurfaceSample> seeds = sampleSurface(shape, sourceSpacing);
  sources.clear();
  for (const SurfaceSample& s : seeds) {
    float depth = 1.5f * sourceSpacing;
    for (int it = 0; it < 12; ++it) {
      const glm::vec3 y = s.position - depth * s.normal;
      if (shape.distance(y) <= -0.6f * depth) break;
      depth *= 0.8f;
    }
    sources.push_back(s.position - depth * s.normal);
  }
  // A core far below the sources' depth: the kernel is a point source's wherever the fluid is (a core
  // comparable to the depth would weaken the near field that the fit sees against the far field it makes,
  // biasing the dipole moment, and so the added mass, by percents).
  regularization = 0.05f * sourceSpacing;
  const std::size_t m = collocation.size(), n = sources.size();
  // A (m x n): normal velocity at collocation point i of a unit source j.
  std::vector<double> a(m * n);
  parallel::forEach(
      0, m,
      [&](std::size_t i) {
        const glm::dvec3 x(collocation[i].position), nn(collocation[i].normal);
        for (std::size_t j = 0; j < n; ++j)
          a[i * n + j] = glm::dot(nn, sourceKernel(x, glm::dvec3(sources[j]), regularization));
      },
      16);
  // Normal equations, rows weighted by the area each point stands for, plus the zero-net-flux row.
  std::vector<double> ata(n * n, 0.0);
  parallel::forEach(
      0, n,
      [&](std::size_t r) {
        for (std::size_t c = 0; c <= r; ++c) {
          double s = 0.0;
          for (std::size_t i = 0; i < m; ++i) s += collocation[i].area * a[i * n + r] * a[i * n + c];
          ata[r * n + c] = s;
        }
      },
      4);
  double trace = 0.0;
  for (std::size_t r = 0; r < n; ++r) trace += ata[r * n + r];
  const double flux = 10.0 * trace / double(n), ridge = 1e-11 * trace / double(n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c <= r; ++c) {
      ata[r * n + c] += flux + (r == c ? ridge : 0.0);
      ata[c * n + r] = ata[r * n + c];
    }
  // P = (A^T W A + ...)^-1 A^T W: one right-hand side per collocation point.
  std::vector<double> rhs(n * m);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < n; ++j) rhs[i * n + j] = collocation[i].area * a[i * n + j];
  choleskySolve(ata, n, rhs, m);
  pseudoInverse.assign(n * m, 0.0);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < n; ++j) pseudoInverse[j * m + i] = rhs[i * n + j];

  // Added mass per unit density, from the far field of the translating body's sources (Landau & Lifshitz,
  // Fluid Mechanics, section 11): with zero net source the potential is a dipole of moment
  // A = sum_j q_j y_j / (4 pi), and 4 pi rho A_i = m_ik U_k + rho V U_i. No surface quadrature enters.
  std::vector<double> b(m), q(n);
  const double volume = shape.volume();
  for (int k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < m; ++i) b[i] = collocation[i].normal[k];
    fit(b, q);
    glm::dvec3 moment(0.0);
    for (std::size_t j = 0; j < n; ++j) moment += q[j] * glm::dvec3(sources[j]);
    moment[k] -= volume;
    addedMass[k] = glm::vec3(moment);
  }
  addedMass = 0.5f * (addedMass + glm::transpose(addedMass));

  // Interior lattice for the buoyancy integral, its weight scaled to the exact volume.
  interior.clear();
  const glm::vec3 half = shape.bounds();
  const float h = 0.5f * spacing;
  int cells[3];
  for (int ax = 0; ax < 3; ++ax) cells[ax] = std::max(1, int(std::ceil(2.0f * half[ax] / h)));
  for (int k = 0; k < cells[2]; ++k)
    for (int j = 0; j < cells[1]; ++j)
      for (int i = 0; i < cells[0]; ++i) {
        const glm::vec3 p = -half + h * (glm::vec3(float(i), float(j), float(k)) + 0.5f);
        if (shape.distance(p) < 0.0f) interior.push_back(p);
      }
  if (interior.empty()) interior.push_back(glm::vec3(0.0f));
  interiorWeight = shape.volume() / double(interior.size());
}

void BodyBoundary::fit(std::span<const double> b, std::span<double> q) const {
  const std::size_t m = collocation.size(), n = sources.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double* row = pseudoInverse.data() + j * m;
    double s = 0.0;
    for (std::size_t i = 0; i < m; ++i) s += row[i] * b[i];
    q[j] = s;
  }
}

void BodySystem::load(SceneBodies scene, float spacing) {
  plane_ = scene.plane;
  bodies_ = std::move(scene.bodies);
  spacing_ = spacing;
  boundaries_.assign(bodies_.size(), {});
  for (std::size_t b = 0; b < bodies_.size(); ++b)
    boundaries_[b].build(bodies_[b].geometry, spacing, bodies_[b].name);
  refresh();
  sourceStrength_.assign(sourcePosition_.size(), 0.0);
}

void BodySystem::refresh() {
  collocation_.clear();
  collocationNormal_.clear();
  collocationStart_.assign(1, 0);
  sourcePosition_.clear();
  sourceCore_.clear();
  sourceStart_.assign(1, 0);
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    const Body& body = bodies_[b];
    for (const SurfaceSample& s : boundaries_[b].collocation) {
      collocation_.push_back(body.toWorld(s.position));
      collocationNormal_.push_back(body.orientation * s.normal);
    }
    collocationStart_.push_back(collocation_.size());
    for (const glm::vec3& y : boundaries_[b].sources) {
      sourcePosition_.push_back(body.toWorld(y));
      sourceCore_.push_back(boundaries_[b].regularization);
    }
    sourceStart_.push_back(sourcePosition_.size());
  }
  if (plane_) {
    // A source's image in a plane is an equal source at the mirror point.
    const std::size_t count = sourcePosition_.size();
    for (std::size_t j = 0; j < count; ++j) {
      sourcePosition_.push_back(plane_->mirror(sourcePosition_[j]));
      sourceCore_.push_back(sourceCore_[j]);
    }
  }
  sourceStrength_.resize(sourcePosition_.size(), 0.0);
}

void BodySystem::solve(std::span<const glm::vec3> u, const glm::vec3& freeStream) {
  const std::size_t nb = bodies_.size();
  const std::size_t own = sourceStart_.back();
  std::vector<std::vector<double>> base(nb), rhs(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t s = collocationStart_[b], e = collocationStart_[b + 1];
    base[b].resize(e - s);
    for (std::size_t i = s; i < e; ++i)
      base[b][i - s] = double(
          glm::dot(bodies_[b].pointVelocity(collocation_[i]) - u[i] - freeStream, collocationNormal_[i]));
  }
  std::fill(sourceStrength_.begin(), sourceStrength_.end(), 0.0);
  // Block Gauss-Seidel over the bodies: each fits what the vortons, the stream and the other bodies' (and
  // every image's) current sources leave on it.
  const bool coupled = nb > 1 || plane_.has_value();
  const int sweeps = coupled ? 4 : 1;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    for (std::size_t b = 0; b < nb; ++b) {
      const std::size_t s = collocationStart_[b], e = collocationStart_[b + 1];
      rhs[b] = base[b];
      if (coupled) {
        parallel::forEach(
            s, e,
            [&](std::size_t i) {
              glm::dvec3 v(0.0);
              const glm::dvec3 x(collocation_[i]);
              for (std::size_t j = 0; j < sourcePosition_.size(); ++j) {
                if (j >= sourceStart_[b] && j < sourceStart_[b + 1]) continue;  // its own sources
                if (sourceStrength_[j] == 0.0) continue;
                v += sourceStrength_[j] * sourceKernel(x, glm::dvec3(sourcePosition_[j]), sourceCore_[j]);
              }
              rhs[b][i - s] -= glm::dot(v, glm::dvec3(collocationNormal_[i]));
            },
            16);
      }
      std::span<double> q(sourceStrength_.data() + sourceStart_[b], sourceStart_[b + 1] - sourceStart_[b]);
      boundaries_[b].fit(rhs[b], q);
      if (plane_)
        for (std::size_t j = sourceStart_[b]; j < sourceStart_[b + 1]; ++j)
          sourceStrength_[own + j] = sourceStrength_[j];
    }
  }
}

void BodySystem::addVelocity(std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                             std::span<glm::mat3> gradient) const {
  if (bodies_.empty()) return;
  const std::size_t ns = sourcePosition_.size();
  const bool withGradient = !gradient.empty();
  parallel::forEach(
      0, at.size(),
      [&](std::size_t i) {
        const glm::vec3 x = at[i];
        glm::vec3 u(0.0f);
        glm::mat3 g(0.0f);
        for (std::size_t j = 0; j < ns; ++j) {
          const glm::vec3 r = x - sourcePosition_[j];
          const float s = glm::dot(r, r) + sourceCore_[j] * sourceCore_[j];
          const float inv = 1.0f / (s * std::sqrt(s));
          const float q = float(sourceStrength_[j] / kFourPi);
          u += (q * inv) * r;
          if (withGradient) {
            // d u_a / d x_b = q (delta_ab / s^1.5 - 3 r_a r_b / s^2.5): symmetric.
            const float c = 3.0f * q * inv / s;
            for (int bcol = 0; bcol < 3; ++bcol) {
              g[bcol] -= (c * r[bcol]) * r;
              g[bcol][bcol] += q * inv;
            }
          }
        }
        velocity[i] += u;
        if (withGradient) gradient[i] += g;
      },
      256);
}

glm::vec3 BodySystem::buoyancy(std::size_t i, const BodyMotionSettings& s,
                               const UniformGrid<float>& density) const {
  const Body& b = bodies_[i];
  const BodyBoundary& bb = boundaries_[i];
  double mass = 0.0;
  const GridGeometry& g = density.geometry();
  const glm::vec3 lo = g.origin, hi = density.empty() ? lo : g.extentMax();
  for (const glm::vec3& p : bb.interior) {
    const glm::vec3 x = b.toWorld(p);
    double rho = s.ambientDensity;
    if (!density.empty() && glm::all(glm::greaterThanEqual(x, lo)) && glm::all(glm::lessThanEqual(x, hi)))
      rho += double(density.sample(x));
    mass += rho * bb.interiorWeight;
  }
  return -float(mass) * s.gravity;
}

glm::mat3 BodySystem::addedMass(std::size_t i, double ambientDensity) const {
  const glm::mat3 r = glm::mat3_cast(bodies_[i].orientation);
  return float(ambientDensity) * (r * boundaries_[i].addedMass * glm::transpose(r));
}

void BodySystem::advance(double dt, const BodyMotionSettings& s, const UniformGrid<float>& density) {
  if (bodies_.empty()) return;
  const float h = float(dt);
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    Body& b = bodies_[i];
    if (b.motion == BodyMotion::Static) continue;
    if (b.motion == BodyMotion::Dynamic) {
      // (m + M_a) dV/dt = m g + B: the added mass on the left keeps a light body's step stable.
      const float m = float(b.mass());
      const glm::vec3 force = m * s.gravity + buoyancy(i, s, density);
      const glm::mat3 inertia = glm::mat3(m) + addedMass(i, s.ambientDensity);
      b.velocity += h * (glm::inverse(inertia) * force);
    }
    b.position += h * b.velocity;
    const float w = glm::length(b.angularVelocity);
    if (w > 0.0f)
      b.orientation = glm::normalize(glm::angleAxis(w * h, b.angularVelocity / w) * b.orientation);
  }
  contact();
  refresh();
}

void BodySystem::contact() {
  const float h = 0.25f * spacing_;
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    Body& a = bodies_[i];
    if (a.motion != BodyMotion::Dynamic) continue;
    // Against the plane: the deepest surface point is lifted onto it; the normal velocity is reflected.
    if (plane_) {
      float deepest = 0.0f;
      for (const SurfaceSample& s : boundaries_[i].collocation)
        deepest = std::min(deepest, plane_->distance(a.toWorld(s.position)));
      if (deepest < 0.0f) {
        a.position -= deepest * plane_->normal;
        const float vn = glm::dot(a.velocity, plane_->normal);
        if (vn < 0.0f) a.velocity -= (1.0f + a.restitution) * vn * plane_->normal;
      }
    }
    // Against the other bodies: surface points of `a` inside body `o` push `a` out along o's normal.
    for (std::size_t j = 0; j < bodies_.size(); ++j) {
      if (j == i) continue;
      const Body& o = bodies_[j];
      if (glm::length(a.position - o.position) >
          glm::length(a.geometry.bounds()) + glm::length(o.geometry.bounds()))
        continue;
      float deepest = 0.0f;
      glm::vec3 n(0.0f);
      for (const SurfaceSample& s : boundaries_[i].collocation) {
        const glm::vec3 x = a.toWorld(s.position);
        const float d = o.distance(x);
        if (d < deepest) {
          deepest = d;
          n = o.normal(x, h);
        }
      }
      if (deepest < 0.0f) {
        const bool bothFree = o.motion == BodyMotion::Dynamic;
        const glm::vec3 rel = a.velocity - o.velocity;
        const float vn = glm::dot(rel, n);
        if (bothFree) {
          const float ma = float(a.mass()), mo = float(o.mass());
          a.position -= deepest * (mo / (ma + mo)) * n;
          if (vn < 0.0f) a.velocity -= (1.0f + a.restitution) * vn * (mo / (ma + mo)) * n;
        } else {
          a.position -= deepest * n;
          if (vn < 0.0f) a.velocity -= (1.0f + a.restitution) * vn * n;
        }
      }
    }
  }
}

float BodySystem::maxSurfaceSpeed() const {
  float v = 0.0f;
  for (const Body& b : bodies_)
    v = std::max(v,
                 glm::length(b.velocity) + glm::length(b.angularVelocity) * glm::length(b.geometry.bounds()));
  return v;
}

std::vector<BodyView> BodySystem::views() const {
  std::vector<BodyView> out;
  for (const Body& b : bodies_) out.push_back(b.view());
  return out;
}

}  // namespace eddy
