#include "sim/bodies/body_system.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/velocity/target_clones.h"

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

void BodyBoundary::build(const ShapeGeometry& shape, float spacing, const std::string& name,
                         const Plane* mirror) {
  imaged = mirror != nullptr;
  this->spacing = spacing;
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
        for (std::size_t j = 0; j < n; ++j) {
          glm::dvec3 k = sourceKernel(x, glm::dvec3(sources[j]), regularization);
          if (mirror) k += sourceKernel(x, glm::dvec3(mirror->mirror(sources[j])), regularization);
          a[i * n + j] = glm::dot(nn, k);
        }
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

  buildFarField();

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

void BodyBoundary::buildFarField() {
  // Reach: the sphere about the origin holding every source and collocation point.
  float reach = 0.0f;
  for (const glm::vec3& y : sources) reach = std::max(reach, glm::length(y));
  for (const SurfaceSample& c : collocation) reach = std::max(reach, glm::length(c.position));
  const auto sphere = [](std::size_t count, float radius) {
    std::vector<glm::vec3> p(count);
    for (std::size_t i = 0; i < count; ++i) {
      const float z = 1.0f - 2.0f * (float(i) + 0.5f) / float(count), r = std::sqrt(1.0f - z * z);
      const float phi = float(i) * 2.39996323f;  // the golden angle
      p[i] = radius * glm::vec3(r * std::cos(phi), r * std::sin(phi), z);
    }
    return p;
  };
  constexpr std::size_t kEquivalent = 96, kCheck = 192;
  equivalent = sphere(kEquivalent, 1.05f * reach);
  const std::vector<glm::vec3> check = sphere(kCheck, 2.0f * reach);
  farRadius = 2.5f * reach;
  const std::size_t ne = equivalent.size(), nc = check.size(), n = sources.size();
  auto potential = [](const glm::vec3& x, const glm::vec3& y) {
    return -1.0 / (kFourPi * double(glm::length(x - y)));
  };
  // Normal equations of the potential match on the check sphere, lightly regularized.
  std::vector<double> k(nc * ne), ktk(ne * ne, 0.0), rhs(n * ne, 0.0);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t e = 0; e < ne; ++e) k[c * ne + e] = potential(check[c], equivalent[e]);
  for (std::size_t r = 0; r < ne; ++r)
    for (std::size_t c = 0; c < ne; ++c)
      for (std::size_t i = 0; i < nc; ++i) ktk[r * ne + c] += k[i * ne + r] * k[i * ne + c];
  double trace = 0.0;
  for (std::size_t r = 0; r < ne; ++r) trace += ktk[r * ne + r];
  for (std::size_t r = 0; r < ne; ++r) ktk[r * ne + r] += 1e-12 * trace / double(ne);
  // Right-hand sides: K^T times the potential of each unit source on the check sphere (one column each).
  parallel::forEach(
      0, n,
      [&](std::size_t j) {
        for (std::size_t i = 0; i < nc; ++i) {
          const double f = potential(check[i], sources[j]);
          for (std::size_t e = 0; e < ne; ++e) rhs[j * ne + e] += k[i * ne + e] * f;
        }
      },
      16);
  choleskySolve(ktk, ne, rhs, n);
  equivalentMap.assign(ne * n, 0.0);
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t e = 0; e < ne; ++e) equivalentMap[e * n + j] = rhs[j * ne + e];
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

void BodySystem::load(SceneBodies scene, float spacing, std::size_t maxPoints) {
  plane_ = scene.plane;
  bodies_ = std::move(scene.bodies);
  boundaries_.assign(bodies_.size(), {});
  massProperties_.clear();
  for (Body& body : bodies_) {
    massProperties_.push_back(body.geometry.massProperties());
    // A dynamic body's scene velocity is its centroid's (the same as its origin's but for a spinning mesh
    // whose centroid is off its origin); Body::velocity is the origin's.
    if (body.motion == BodyMotion::Dynamic)
      body.velocity -=
          glm::cross(body.angularVelocity, body.orientation * glm::vec3(massProperties_.back().centroid));
  }
  spacing_ = spacing;
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    const Body& body = bodies_[b];
    // Each body at most about maxPoints collocation points (its fit is factored at load, O(points^3)): a
    // large container is sampled coarser, the small bodies beside it keep the spacing.
    float s = spacing;
    if (maxPoints > 0) {
      const std::size_t count = sampleSurface(body.geometry, s).size();
      if (count > maxPoints) s *= std::sqrt(float(count) / float(maxPoints));
    }
    // A static body beside the plane has its sources' images in its fit: no sweep couples it to the plane.
    std::optional<Plane> local;
    if (plane_ && body.motion == BodyMotion::Static)
      local =
          Plane{body.toLocal(plane_->point), glm::conjugate(body.orientation) * plane_->normal, plane_->name};
    boundaries_[b].build(body.geometry, s, body.name, local ? &*local : nullptr);
    spacing_ = std::min(spacing_, s);
  }
  refresh();
}

void BodySystem::Points::clear() {
  x.clear();
  y.clear();
  z.clear();
  q.clear();
  core2.clear();
}

void BodySystem::Points::push(const glm::vec3& p, float c2) {
  x.push_back(p.x);
  y.push_back(p.y);
  z.push_back(p.z);
  q.push_back(0.0f);
  core2.push_back(c2);
}

void BodySystem::place(std::size_t i, const glm::vec3& position, const glm::quat& orientation,
                       const glm::vec3& velocity) {
  Body& b = bodies_[i];
  b.position = position;
  b.orientation = orientation;
  b.velocity = velocity;
  b.flowBefore = Body::FlowSample{};  // the jump is the hand's, not the flow's
  // A fit that holds the plane's images holds them for where the body was: refit it without them (once),
  // so that the sweeps couple it to the plane wherever it goes.
  if (boundaries_[i].imaged) boundaries_[i].build(b.geometry, boundaries_[i].spacing, b.name, nullptr);
  refresh();
}

void BodySystem::refresh() {
  collocation_.clear();
  collocationNormal_.clear();
  collocationStart_.assign(1, 0);
  clusters_.clear();
  fine_.clear();
  equivalent_.clear();
  strengthStart_.assign(1, 0);
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    const Body& body = bodies_[b];
    const BodyBoundary& bb = boundaries_[b];
    for (const SurfaceSample& s : bb.collocation) {
      collocation_.push_back(body.toWorld(s.position));
      collocationNormal_.push_back(body.orientation * s.normal);
    }
    collocationStart_.push_back(collocation_.size());
    strengthStart_.push_back(strengthStart_.back() + bb.sources.size());
    // The body's cluster, then (with a plane) its image: a source's image in a plane is an equal source
    // at the mirror point.
    for (int image = 0; image < (plane_ ? 2 : 1); ++image) {
      auto place = [&](const glm::vec3& local) {
        const glm::vec3 w = body.toWorld(local);
        return image ? plane_->mirror(w) : w;
      };
      Cluster c;
      c.center = place(glm::vec3(0.0f));
      c.far2 = bb.farRadius * bb.farRadius;
      c.body = b;
      c.image = image == 1;
      c.begin = fine_.size();
      for (const glm::vec3& y : bb.sources) fine_.push(place(y), bb.regularization * bb.regularization);
      c.end = fine_.size();
      c.equivalentBegin = equivalent_.size();
      for (const glm::vec3& y : bb.equivalent) equivalent_.push(place(y), 0.0f);
      c.equivalentEnd = equivalent_.size();
      clusters_.push_back(c);
    }
  }
  strength_.resize(strengthStart_.back(), 0.0);
  for (std::size_t b = 0; b < bodies_.size(); ++b) publish(b);
}

void BodySystem::publish(std::size_t b) {
  const BodyBoundary& bb = boundaries_[b];
  const double* q = strength_.data() + strengthStart_[b];
  const std::size_t n = bb.sources.size(), ne = bb.equivalent.size();
  for (const Cluster& c : clusters_) {
    if (c.body != b) continue;
    for (std::size_t j = 0; j < n; ++j) fine_.q[c.begin + j] = float(q[j] / kFourPi);
    for (std::size_t e = 0; e < ne; ++e) {
      double s = 0.0;
      for (std::size_t j = 0; j < n; ++j) s += bb.equivalentMap[e * n + j] * q[j];
      equivalent_.q[c.equivalentBegin + e] = float(s / kFourPi);
    }
  }
}

namespace {

// Adds the velocity q r / s^1.5 (s = r^2 + core^2) of points [begin, end) at x, and its gradient
// q (I / s^1.5 - 3 r r^T / s^2.5) when g is not null.
struct SourceArrays {
  const float *x, *y, *z, *q, *core2;
};

EDDY_TARGET_CLONES void sumSources(SourceArrays p, std::size_t begin, std::size_t end, const glm::vec3& x,
                                   glm::vec3& u, glm::mat3* g) {
  float ux = 0, uy = 0, uz = 0;
  if (!g) {
#pragma omp simd reduction(+ : ux, uy, uz)
    for (std::size_t j = begin; j < end; ++j) {
      const float rx = x.x - p.x[j], ry = x.y - p.y[j], rz = x.z - p.z[j];
      const float s = rx * rx + ry * ry + rz * rz + p.core2[j];
      const float w = p.q[j] / (s * std::sqrt(s));
      ux += w * rx;
      uy += w * ry;
      uz += w * rz;
    }
    u += glm::vec3(ux, uy, uz);
    return;
  }
  float gxx = 0, gyy = 0, gzz = 0, gxy = 0, gxz = 0, gyz = 0, trace = 0;
#pragma omp simd reduction(+ : ux, uy, uz, gxx, gyy, gzz, gxy, gxz, gyz, trace)
  for (std::size_t j = begin; j < end; ++j) {
    const float rx = x.x - p.x[j], ry = x.y - p.y[j], rz = x.z - p.z[j];
    const float s = rx * rx + ry * ry + rz * rz + p.core2[j];
    const float w = p.q[j] / (s * std::sqrt(s)), c = 3.0f * w / s;
    ux += w * rx;
    uy += w * ry;
    uz += w * rz;
    trace += w;
    gxx -= c * rx * rx;
    gyy -= c * ry * ry;
    gzz -= c * rz * rz;
    gxy -= c * rx * ry;
    gxz -= c * rx * rz;
    gyz -= c * ry * rz;
  }
  u += glm::vec3(ux, uy, uz);
  // Symmetric: column b = du/dx_b.
  *g += glm::mat3(gxx + trace, gxy, gxz, gxy, gyy + trace, gyz, gxz, gyz, gzz + trace);
}

template <typename P>
SourceArrays arrays(const P& p) {
  return {p.x.data(), p.y.data(), p.z.data(), p.q.data(), p.core2.data()};
}

}  // namespace

template <typename Keep>
void BodySystem::accumulate(const glm::vec3& x, glm::vec3& u, glm::mat3* g, Keep keep) const {
  for (const Cluster& c : clusters_) {
    if (!keep(c)) continue;
    const glm::vec3 d = x - c.center;
    if (glm::dot(d, d) > c.far2)
      sumSources(arrays(equivalent_), c.equivalentBegin, c.equivalentEnd, x, u, g);
    else
      sumSources(arrays(fine_), c.begin, c.end, x, u, g);
  }
}

void BodySystem::solve(std::span<const glm::vec3> u, const glm::vec3& freeStream) {
  const std::size_t nb = bodies_.size();
  // Scratch kept across calls: solve runs at every velocity evaluation.
  std::vector<std::vector<double>>& base = baseScratch_;
  std::vector<std::vector<double>>& rhs = rhsScratch_;
  base.resize(nb);
  rhs.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t s = collocationStart_[b], e = collocationStart_[b + 1];
    base[b].resize(e - s);
    for (std::size_t i = s; i < e; ++i)
      base[b][i - s] = double(
          glm::dot(bodies_[b].pointVelocity(collocation_[i]) - u[i] - freeStream, collocationNormal_[i]));
  }
  std::fill(strength_.begin(), strength_.end(), 0.0);
  for (std::size_t b = 0; b < nb; ++b) publish(b);
  // Block Gauss-Seidel over the bodies: each fits what the vortons, the stream and the other bodies' (and
  // the images' not already in its fit) current sources leave on it. One body whose fit holds its image
  // needs no sweep; otherwise sweeps run until the strengths change by less than 1e-4 of their size.
  bool coupled = nb > 1;
  for (std::size_t b = 0; b < nb; ++b) coupled = coupled || (plane_ && !boundaries_[b].imaged);
  const int maxSweeps = coupled ? 8 : 1;
  std::vector<double>& previous = previousScratch_;
  for (int sweep = 0; sweep < maxSweeps; ++sweep) {
    previous = strength_;
    for (std::size_t b = 0; b < nb; ++b) {
      const std::size_t s = collocationStart_[b], e = collocationStart_[b + 1];
      rhs[b] = base[b];
      if (coupled) {
        const bool imaged = boundaries_[b].imaged;
        parallel::forEach(
            s, e,
            [&](std::size_t i) {
              glm::vec3 v(0.0f);
              accumulate(collocation_[i], v, nullptr,
                         [&](const Cluster& c) { return c.body != b || (c.image && !imaged); });
              rhs[b][i - s] -= double(glm::dot(v, collocationNormal_[i]));
            },
            64);
      }
      boundaries_[b].fit(rhs[b], std::span<double>(strength_.data() + strengthStart_[b],
                                                   strengthStart_[b + 1] - strengthStart_[b]));
      publish(b);
    }
    if (sweep > 0) {
      double change = 0.0, size = 0.0;
      for (std::size_t j = 0; j < strength_.size(); ++j) {
        change = std::max(change, std::abs(strength_[j] - previous[j]));
        size = std::max(size, std::abs(strength_[j]));
      }
      if (change <= 1e-4 * size) break;
    }
  }
}

void BodySystem::addVelocity(std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                             std::span<glm::mat3> gradient) const {
  if (bodies_.empty()) return;
  const bool withGradient = !gradient.empty();
  parallel::forEach(
      0, at.size(),
      [&](std::size_t i) {
        glm::vec3 u(0.0f);
        glm::mat3 g(0.0f);
        accumulate(at[i], u, withGradient ? &g : nullptr, [](const Cluster&) { return true; });
        velocity[i] += u;
        if (withGradient) gradient[i] += g;
      },
      64);
}

glm::vec3 BodySystem::buoyancy(std::size_t i, const BodyMotionSettings& s, const UniformGrid<float>& density,
                               glm::vec3* torque, const glm::vec3& about) const {
  const Body& b = bodies_[i];
  const BodyBoundary& bb = boundaries_[i];
  double mass = 0.0;
  glm::dvec3 moment(0.0);  // sum of (x - about) * displaced mass
  const GridGeometry& g = density.geometry();
  const glm::vec3 lo = g.origin, hi = density.empty() ? lo : g.extentMax();
  for (const glm::vec3& p : bb.interior) {
    const glm::vec3 x = b.toWorld(p);
    double rho = s.ambientDensity;
    if (!density.empty() && glm::all(glm::greaterThanEqual(x, lo)) && glm::all(glm::lessThanEqual(x, hi)))
      rho += double(density.sample(x));
    mass += rho * bb.interiorWeight;
    moment += (rho - s.ambientDensity) * bb.interiorWeight * glm::dvec3(x - about);
  }
  // Each interior point's share -rho w g acts at the point: the torque is (sum (x - about) rho w) x (-g).
  // The ambient part acts at the solid's centroid exactly and is taken there; only the density excess is
  // summed point by point (the interior lattice's own centroid is off the solid's by up to a spacing).
  moment += s.ambientDensity * massProperties_[i].volume * glm::dvec3(centroid(i) - about);
  if (torque) *torque = glm::vec3(glm::cross(moment, -glm::dvec3(s.gravity)));
  return -float(mass) * s.gravity;
}

glm::mat3 BodySystem::inertia(std::size_t i) const {
  const glm::mat3 r = glm::mat3_cast(bodies_[i].orientation);
  return float(bodies_[i].density) * (r * glm::mat3(massProperties_[i].inertia) * glm::transpose(r));
}

glm::vec3 BodySystem::centroid(std::size_t i) const {
  return bodies_[i].toWorld(glm::vec3(massProperties_[i].centroid));
}

glm::mat3 BodySystem::addedMass(std::size_t i, double ambientDensity) const {
  const glm::mat3 r = glm::mat3_cast(bodies_[i].orientation);
  return float(ambientDensity) * (r * boundaries_[i].addedMass * glm::transpose(r));
}

double sphereDragCoefficient(double reynolds) {
  if (!(reynolds > 0.0)) return 0.0;
  return reynolds < 1000.0 ? 24.0 / reynolds * (1.0 + 0.15 * std::pow(reynolds, 0.687)) : 0.44;
}

std::vector<glm::vec3> BodySystem::flowPoints() const {
  std::vector<glm::vec3> points;
  for (std::size_t i = 0; i < bodies_.size(); ++i)
    if (bodies_[i].motion == BodyMotion::Dynamic) points.push_back(centroid(i));
  return points;
}

void BodySystem::sampleFlow(double t, std::span<const glm::vec3> u, std::span<const glm::mat3> gradient) {
  std::size_t k = 0;
  for (Body& b : bodies_) {
    if (b.motion != BodyMotion::Dynamic) continue;
    if (k >= u.size()) break;
    if (b.flow.time >= 0.0 && b.flow.time != t) b.flowBefore = b.flow;
    b.flow = {t, u[k], k < gradient.size() ? gradient[k] : glm::mat3(0.0f)};
    ++k;
  }
}

glm::vec3 BodySystem::flowAcceleration(std::size_t i, const glm::vec3& centroidVelocity) const {
  const Body& b = bodies_[i];
  // Along the path: the last two samples' difference. With one sample the flow's time derivative is not
  // known, and the convective part alone can point the wrong way (ahead of a travelling vortex the two
  // nearly cancel), so the first step after a release or a drag takes none.
  const double span = b.flow.time - b.flowBefore.time;
  if (b.flow.time < 0.0 || b.flowBefore.time < 0.0 || !(span > 0.0)) return glm::vec3(0.0f);
  const glm::vec3 alongPath = (b.flow.velocity - b.flowBefore.velocity) / float(span);
  return alongPath + b.flow.gradient * (b.flow.velocity - centroidVelocity);
}

void BodySystem::advance(double dt, const BodyMotionSettings& s, const UniformGrid<float>& density,
                         double t) {
  if (bodies_.empty()) return;
  const float h = float(dt);
  auto rotate = [](glm::quat q, const glm::vec3& w, float t) {
    const float speed = glm::length(w);
    return speed > 0.0f ? glm::normalize(glm::angleAxis(speed * t, w / speed) * q) : q;
  };
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    Body& b = bodies_[i];
    if (b.motion == BodyMotion::Static) continue;
    if (b.motion == BodyMotion::Dynamic ? !s.moveDynamic : !s.moveKinematic) continue;
    if (b.motion != BodyMotion::Dynamic && !b.keyframes.empty()) {
      b.followKeyframes(t);
      continue;
    }
    if (b.motion != BodyMotion::Dynamic) {
      b.position += h * b.velocity;
      b.orientation = rotate(b.orientation, b.angularVelocity, h);
      continue;
    }
    // The centroid moves under the forces, the body turns about it. Body::velocity is its origin's.
    const glm::vec3 localCentroid(massProperties_[i].centroid);
    const glm::vec3 arm = b.orientation * localCentroid;  // origin -> centroid
    glm::vec3 c = b.position + arm;
    glm::vec3 vc = b.velocity + glm::cross(b.angularVelocity, arm);
    // (m + M_a) dV/dt = m g + B + (rho0 V + M_a) Du/Dt: the added mass on the left keeps a light body's
    // step stable; the last term is the flow's push (Du/Dt from the samples, so explicit).
    const float m = float(b.mass());
    glm::vec3 torque(0.0f);
    glm::vec3 force(0.0f);
    glm::mat3 translational(m);
    double inertiaScale = 1.0;
    if (s.loads) {
      const BodyLoad& load = (*s.loads)[i];
      force = m * s.gravity + load.force;
      torque = load.torque;
      translational = glm::mat3(m + load.extraMass);
      inertiaScale = 1.0 + double(load.extraMass) / double(m);
    } else {
      const glm::mat3 added = addedMass(i, s.ambientDensity);
      const glm::mat3 displaced(float(s.ambientDensity * b.geometry.volume()));
      force =
          m * s.gravity + buoyancy(i, s, density, &torque, c) + (displaced + added) * flowAcceleration(i, vc);
      translational += added;
    }
    if (!s.loads && s.drag && s.ambientDensity > 0.0) {
      // F = -k (V - u) with k = rho0 C_D A |V - u| / 2 of the equivalent sphere, at this step's |V - u|;
      // implicit in V: (M + k dt) V' = M V + dt (F + k u).
      const double diameter = std::cbrt(6.0 * b.geometry.volume() / 3.14159265358979323846);
      const glm::vec3 u = b.flow.time >= 0.0 ? b.flow.velocity : glm::vec3(0.0f);
      const double slip = glm::length(vc - u);
      const double reynolds = slip * diameter / s.dragViscosity;
      // C_D |w| stays finite as Re -> 0 (Stokes: 24 nu / d).
      const double cdSlip = reynolds > 0.0 ? sphereDragCoefficient(reynolds) * slip : 0.0;
      const float k =
          float(0.5 * s.ambientDensity * cdSlip * 0.25 * 3.14159265358979323846 * diameter * diameter);
      vc = glm::inverse(translational + glm::mat3(k * h)) * (translational * vc + h * (force + k * u));
    } else {
      vc += h * (glm::inverse(translational) * force);
    }
    // dL/dt = torque for L = I w (world frame); w follows from L and the turned inertia tensor. The turn is
    // the midpoint rule's (by the spin at the half-turned orientation), second order in h.
    // In double: the stored float spin is then the step's only rounding of L.
    const glm::dmat3 bodyInertia = inertiaScale * b.density * massProperties_[i].inertia;
    const auto worldInertia = [&](const glm::quat& q) {
      const glm::dmat3 r(glm::mat3_cast(q));
      return r * bodyInertia * glm::transpose(r);
    };
    const glm::quat q0 = b.orientation;
    const glm::dvec3 L = worldInertia(q0) * glm::dvec3(b.angularVelocity) + double(h) * glm::dvec3(torque);
    const auto spin = [&](const glm::quat& q) { return glm::vec3(glm::inverse(worldInertia(q)) * L); };
    b.orientation = rotate(q0, spin(rotate(q0, spin(q0), 0.5f * h)), h);
    b.angularVelocity = spin(b.orientation);
    c += h * vc;
    const glm::vec3 arm1 = b.orientation * localCentroid;
    b.position = c - arm1;
    b.velocity = vc - glm::cross(b.angularVelocity, arm1);
  }
  contact(s.ambientDensity, h, glm::length(s.gravity));
  refresh();
}

// The state a contact solve changes: a body's centroid velocity and spin, and the inverses of its
// translational mass (with the fluid's added mass) and of its inertia about the centroid. An immovable
// partner (the plane, a static or kinematic body) has zero inverses and keeps its velocities.
struct BodySystem::ContactBody {
  glm::vec3 c{0.0f}, vc{0.0f}, w{0.0f};
  glm::mat3 invM{0.0f}, invI{0.0f};
  glm::vec3 velocity(const glm::vec3& x) const { return vc + glm::cross(w, x - c); }
  void apply(const glm::vec3& impulse, const glm::vec3& x) {
    vc += invM * impulse;
    w += invI * glm::cross(x - c, impulse);
  }
  // The inverse effective mass along d at x: d . (M^-1 d + I^-1 (r x d) x r).
  float inverseMass(const glm::vec3& x, const glm::vec3& d) const {
    const glm::vec3 r = x - c;
    return glm::dot(invM * d, d) + glm::dot(glm::cross(invI * glm::cross(r, d), r), d);
  }
};

BodySystem::ContactBody BodySystem::contactBody(std::size_t i, double ambientDensity) const {
  const Body& b = bodies_[i];
  ContactBody s;
  s.c = centroid(i);
  s.vc = b.velocity + glm::cross(b.angularVelocity, s.c - b.position);
  s.w = b.angularVelocity;
  if (b.motion == BodyMotion::Dynamic) {
    s.invM = glm::inverse(glm::mat3(float(b.mass())) + addedMass(i, ambientDensity));
    s.invI = glm::inverse(inertia(i));
  }
  return s;
}

void BodySystem::storeContactBody(std::size_t i, const ContactBody& s) {
  Body& b = bodies_[i];
  if (b.motion != BodyMotion::Dynamic) return;
  b.angularVelocity = s.w;
  b.velocity = s.vc - glm::cross(s.w, s.c - b.position);
}

// Normal impulses at the contact points, solved together by projected Gauss-Seidel with accumulated impulses
// (each point's total stays a push, never a pull; Catto's sequential impulses): a point touching (no gap)
// that was approaching leaves at restitution times its approach speed, or rests below `resting`; one a gap
// apart may approach no faster than closes the gap within dt (a speculative contact). Coulomb friction rides
// in the same sweeps: each point's tangential impulse stops its sliding within mu times its normal impulse.
// Point p pushes `a` along normal[p] and `b` the other way.
void BodySystem::solveContacts(ContactBody& a, ContactBody& b, const std::vector<ContactPoint>& points,
                               float dt, float resting, float restitution, float mu) {
  const std::size_t n = points.size();
  std::vector<float> target(n), k(n), total(n, 0.0f);
  std::vector<glm::vec3> t1(n), t2(n);
  std::vector<glm::vec2> tangential(n, glm::vec2(0.0f)), kt(n);
  bool approaching = false;
  for (std::size_t p = 0; p < n; ++p) {
    const ContactPoint& q = points[p];
    const float vn = glm::dot(a.velocity(q.x) - b.velocity(q.x), q.normal);
    approaching = approaching || vn < -q.gap / dt;
    target[p] = q.gap > 1e-6f ? -q.gap / dt : (vn < -resting ? -restitution * vn : 0.0f);
    k[p] = a.inverseMass(q.x, q.normal) + b.inverseMass(q.x, q.normal);
    t1[p] = glm::normalize(
        glm::cross(q.normal, std::abs(q.normal.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0)));
    t2[p] = glm::cross(q.normal, t1[p]);
    kt[p] = glm::vec2(a.inverseMass(q.x, t1[p]) + b.inverseMass(q.x, t1[p]),
                      a.inverseMass(q.x, t2[p]) + b.inverseMass(q.x, t2[p]));
  }
  if (!approaching) return;  // (a body resting or sliding on another approaches it by gravity's step)
  for (int sweep = 0; sweep < 30; ++sweep) {
    float change = 0.0f, largest = 0.0f;
    for (std::size_t p = 0; p < n; ++p) {
      const ContactPoint& q = points[p];
      const float vn = glm::dot(a.velocity(q.x) - b.velocity(q.x), q.normal);
      const float next = std::max(0.0f, total[p] + (target[p] - vn) / k[p]);
      const float dj = next - total[p];
      total[p] = next;
      a.apply(dj * q.normal, q.x);
      b.apply(-dj * q.normal, q.x);
      change = std::max(change, std::abs(dj));
      largest = std::max(largest, next);
      if (mu > 0.0f && next > 0.0f) {
        const glm::vec3 v = a.velocity(q.x) - b.velocity(q.x);
        glm::vec2 f = tangential[p] - glm::vec2(glm::dot(v, t1[p]), glm::dot(v, t2[p])) / kt[p];
        const float limit = mu * next, size = glm::length(f);
        if (size > limit) f *= limit / size;
        const glm::vec2 df = f - tangential[p];
        tangential[p] = f;
        const glm::vec3 impulse = df.x * t1[p] + df.y * t2[p];
        a.apply(impulse, q.x);
        b.apply(-impulse, q.x);
        change = std::max(change, glm::length(df));
      }
    }
    if (change <= 1e-6f * (largest + 1e-12f)) break;
  }
}

// Body i against the plane: lifted so that its deepest point (its support point along the plane's downward
// normal, exact for the primitives) lies on it; the contact points are that point and the collocation points
// within a quarter spacing of the plane.
void BodySystem::contactPlane(std::size_t i, double ambientDensity, float dt, float gravity) {
  Body& a = bodies_[i];
  const glm::vec3 n = plane_->normal;
  const glm::vec3 down = glm::conjugate(a.orientation) * -n;
  const float deepest = plane_->distance(a.position) - a.geometry.support(down);
  if (!(deepest < 0.0f)) return;
  a.position -= deepest * n;
  const float band = 0.25f * boundaries_[i].spacing;
  std::vector<ContactPoint> points{{a.toWorld(a.geometry.supportPoint(down)), n, 0.0f}};
  for (const SurfaceSample& s : boundaries_[i].collocation) {
    const glm::vec3 x = a.toWorld(s.position);
    const float gap = plane_->distance(x);
    if (gap < band) points.push_back({x, n, std::max(0.0f, gap)});
  }
  ContactBody body = contactBody(i, ambientDensity), ground;
  solveContacts(body, ground, points, dt, 2.0f * gravity * dt, a.restitution, a.friction);
  storeContactBody(i, body);
}

void BodySystem::contact(double ambientDensity, float dt, float gravity) {
  const float h = 0.25f * spacing_;
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    Body& a = bodies_[i];
    if (a.motion != BodyMotion::Dynamic) continue;
    if (plane_) contactPlane(i, ambientDensity, dt, gravity);
    // Against the other bodies: a's surface points inside body o push a out along o's normal there (shared
    // by mass when o is dynamic too); then impulses at a's surface points within a quarter spacing of o,
    // with o's normals, turn and stop both as against the plane.
    for (std::size_t j = 0; j < bodies_.size(); ++j) {
      if (j == i) continue;
      Body& o = bodies_[j];
      if (glm::length(a.position - o.position) >
          glm::length(a.geometry.bounds()) + glm::length(o.geometry.bounds()))
        continue;
      const float band = 0.25f * boundaries_[i].spacing;
      float deepest = 0.0f;
      glm::vec3 n(0.0f);
      std::vector<ContactPoint> points;
      for (const SurfaceSample& s : boundaries_[i].collocation) {
        const glm::vec3 x = a.toWorld(s.position);
        const float d = o.distance(x);
        if (d < band) points.push_back({x, o.normal(x, h), d});
        if (d < deepest) {
          deepest = d;
          n = points.back().normal;
        }
      }
      if (!(deepest < 0.0f)) continue;
      const bool bothFree = o.motion == BodyMotion::Dynamic;
      const float ma = float(a.mass()), mo = float(o.mass());
      const float share = bothFree ? mo / (ma + mo) : 1.0f;
      const glm::vec3 shift = -deepest * n;
      a.position += share * shift;
      if (bothFree) o.position -= (1.0f - share) * shift;
      for (ContactPoint& q : points) {
        q.x += share * shift;
        q.gap = std::max(0.0f, q.gap - deepest);
      }
      ContactBody self = contactBody(i, ambientDensity), other = contactBody(j, ambientDensity);
      solveContacts(self, other, points, dt, 2.0f * gravity * dt, a.restitution,
                    std::sqrt(a.friction * o.friction));
      storeContactBody(i, self);
      storeContactBody(j, other);
    }
  }
}

std::size_t BodySystem::pushOut(std::span<glm::vec3> points, float scale,
                                std::span<const float> radii) const {
  std::size_t moved = 0;
  const float h = 0.25f * spacing_;
  for (const Body& b : bodies_) {
    const float reach = glm::length(b.geometry.bounds());
    moved += parallel::reduce(
        0, points.size(), std::size_t(0),
        [&](std::size_t begin, std::size_t end) {
          std::size_t count = 0;
          for (std::size_t i = begin; i < end; ++i) {
            glm::vec3& x = points[i];
            const float m = radii.empty() ? scale : scale * radii[i];
            if (glm::length(x - b.position) > reach + m) continue;
            for (int it = 0; it < 3; ++it) {
              const float d = b.distance(x);
              if (d >= m) break;
              x += (m - d) * b.normal(x, h);
              if (it == 0) ++count;
            }
          }
          return count;
        },
        [](std::size_t a, std::size_t c) { return a + c; });
  }
  return moved;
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
