#include "sim/bodies/shapes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <glm/vec2.hpp>

#include "sim/bodies/mesh.h"

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

float sdBox(const glm::vec3& p, const glm::vec3& b) {
  const glm::vec3 q = glm::abs(p) - b;
  return glm::length(glm::max(q, glm::vec3(0.0f))) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0f);
}

}  // namespace

float ShapeGeometry::distance(const glm::vec3& p) const {
  const glm::vec3& e = size;
  const float t = thickness;
  switch (shape) {
    case BodyShape::Plane:
      return p.y;
    case BodyShape::Sphere:
      return glm::length(p) - e.x;
    case BodyShape::Box:
      return sdBox(p, e);
    case BodyShape::Capsule: {
      glm::vec3 q = p;
      q.y -= std::clamp(q.y, -e.y, e.y);
      return glm::length(q) - e.x;
    }
    case BodyShape::Cylinder: {
      const glm::vec2 d = glm::abs(glm::vec2(std::hypot(p.x, p.z), p.y)) - glm::vec2(e.x, e.y);
      return std::min(std::max(d.x, d.y), 0.0f) + glm::length(glm::max(d, glm::vec2(0.0f)));
    }
    case BodyShape::OpenBox: {
      const float outer =
          sdBox(p - glm::vec3(0.0f, -0.5f * t, 0.0f), glm::vec3(e.x + t, e.y + 0.5f * t, e.z + t));
      const float cavity = sdBox(p - glm::vec3(0.0f, e.y + t, 0.0f), glm::vec3(e.x, 2.0f * e.y + t, e.z));
      return std::max(outer, -cavity);
    }
    case BodyShape::Tank:
      return std::max(sdBox(p, e + t), -sdBox(p, e));
    case BodyShape::Bowl: {
      const float m = e.x + 0.5f * t;
      const glm::vec2 q(std::hypot(p.x, p.z), p.y);
      const float d = q.y > 0.0f ? glm::length(q - glm::vec2(m, 0.0f)) : std::abs(glm::length(q) - m);
      return d - 0.5f * t;
    }
    case BodyShape::Mesh:
      return mesh ? mesh->distance(p) : INFINITY;
  }
  return 0.0f;
}

glm::vec3 ShapeGeometry::normal(const glm::vec3& p, float h) const {
  const glm::vec3 g(distance(p + glm::vec3(h, 0, 0)) - distance(p - glm::vec3(h, 0, 0)),
                    distance(p + glm::vec3(0, h, 0)) - distance(p - glm::vec3(0, h, 0)),
                    distance(p + glm::vec3(0, 0, h)) - distance(p - glm::vec3(0, 0, h)));
  const float l = glm::length(g);
  return l > 0.0f ? g / l : glm::vec3(0.0f, 1.0f, 0.0f);
}

glm::vec3 ShapeGeometry::supportPoint(const glm::vec3& d) const {
  const glm::vec3& e = size;
  const auto sign = [](float x) { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : 0.0f); };
  const float l = glm::length(d);
  switch (shape) {
    case BodyShape::Sphere:
      return l > 0.0f ? e.x * d / l : glm::vec3(0.0f);
    case BodyShape::Box:
      return e * glm::vec3(sign(d.x), sign(d.y), sign(d.z));
    case BodyShape::Capsule:
      return glm::vec3(0.0f, e.y * sign(d.y), 0.0f) + (l > 0.0f ? e.x * d / l : glm::vec3(0.0f));
    case BodyShape::Cylinder: {
      const float r = std::hypot(d.x, d.z);
      return glm::vec3(r > 0.0f ? e.x * d.x / r : 0.0f, e.y * sign(d.y), r > 0.0f ? e.x * d.z / r : 0.0f);
    }
    case BodyShape::Mesh:
      if (mesh && !mesh->mesh().vertices.empty()) {
        glm::vec3 best = mesh->mesh().vertices.front();
        for (const glm::vec3& v : mesh->mesh().vertices)
          if (glm::dot(v, d) > glm::dot(best, d)) best = v;
        return best;
      }
      break;
    default:
      break;
  }
  const glm::vec3 b = bounds();
  return b * glm::vec3(sign(d.x), sign(d.y), sign(d.z));
}

ShapeGeometry::MassProperties ShapeGeometry::massProperties() const {
  MassProperties m;
  const double a = size.x, b = size.y, c = size.z;
  // Inertia about the centroid of a solid box of half extents (x, y, z) and volume v.
  const auto box = [](double x, double y, double z, double v) {
    return glm::dmat3(v / 3.0 * (y * y + z * z), 0.0, 0.0, 0.0, v / 3.0 * (x * x + z * z), 0.0, 0.0, 0.0,
                      v / 3.0 * (x * x + y * y));
  };
  switch (shape) {
    case BodyShape::Sphere:
      m.volume = volume();
      m.inertia = glm::dmat3(0.4 * m.volume * a * a);
      return m;
    case BodyShape::Box:
      m.volume = volume();
      m.inertia = box(a, b, c, m.volume);
      return m;
    case BodyShape::Cylinder: {  // radius a, half height b, axis y
      m.volume = volume();
      const double across = m.volume * (3.0 * a * a + 4.0 * b * b) / 12.0;
      m.inertia = glm::dmat3(across, 0.0, 0.0, 0.0, 0.5 * m.volume * a * a, 0.0, 0.0, 0.0, across);
      return m;
    }
    case BodyShape::Capsule: {
      // The cylinder (height 2b) and two hemispheres, each with its centroid 3a/8 beyond the cylinder's end
      // and inertia 83/320 v a^2 across its own centroid (parallel axes to the capsule's centre).
      const double vc = kPi * a * a * 2.0 * b, vh = 2.0 / 3.0 * kPi * a * a * a;
      m.volume = vc + 2.0 * vh;
      const double along = 0.5 * vc * a * a + 2.0 * vh * 0.4 * a * a;
      const double across =
          vc * (3.0 * a * a + 4.0 * b * b) / 12.0 + 2.0 * vh * (0.4 * a * a + b * b + 0.75 * b * a);
      m.inertia = glm::dmat3(across, 0.0, 0.0, 0.0, along, 0.0, 0.0, 0.0, across);
      return m;
    }
    case BodyShape::Mesh: {
      if (!mesh) return m;
      // Tetrahedra from the origin to each outward triangle (divergence theorem): volume det / 6, first
      // moment volume (p + q + r) / 4, second moment (volume / 20) (p p^T + q q^T + r r^T + s s^T), s = p + q
      // + r.
      const ObjMesh& o = mesh->mesh();
      glm::dvec3 first(0.0);
      glm::dmat3 second(0.0);
      for (const auto& t : o.triangles) {
        const glm::dvec3 p(o.vertices[t[0]]), q(o.vertices[t[1]]), r(o.vertices[t[2]]);
        const double v = glm::dot(p, glm::cross(q, r)) / 6.0;
        const glm::dvec3 sum = p + q + r;
        m.volume += v;
        first += v * sum / 4.0;
        second += v / 20.0 *
                  (glm::outerProduct(p, p) + glm::outerProduct(q, q) + glm::outerProduct(r, r) +
                   glm::outerProduct(sum, sum));
      }
      if (!(m.volume > 0.0)) return m;
      m.centroid = first / m.volume;
      const glm::dmat3 central = second - m.volume * glm::outerProduct(m.centroid, m.centroid);
      const double trace = central[0][0] + central[1][1] + central[2][2];
      m.inertia = trace * glm::dmat3(1.0) - central;
      return m;
    }
    default: {
      const glm::vec3 e = bounds();
      m.volume = 8.0 * double(e.x) * e.y * e.z;
      m.inertia = box(e.x, e.y, e.z, m.volume);
      return m;
    }
  }
}

glm::vec3 ShapeGeometry::bounds() const {
  const glm::vec3& e = size;
  const float t = thickness;
  switch (shape) {
    case BodyShape::Plane:
      return glm::vec3(INFINITY);
    case BodyShape::Sphere:
      return glm::vec3(e.x);
    case BodyShape::Box:
      return e;
    case BodyShape::Capsule:
      return glm::vec3(e.x, e.y + e.x, e.x);
    case BodyShape::Cylinder:
      return glm::vec3(e.x, e.y, e.x);
    case BodyShape::OpenBox:
    case BodyShape::Tank:
      return e + t;
    case BodyShape::Bowl:
      return glm::vec3(e.x + t, e.x + t, e.x + t);
    case BodyShape::Mesh:
      return mesh ? mesh->bounds() : glm::vec3(0.0f);
  }
  return e;
}

double ShapeGeometry::volume() const {
  const double a = size.x, b = size.y, c = size.z, t = thickness;
  switch (shape) {
    case BodyShape::Plane:
      return INFINITY;
    case BodyShape::Sphere:
      return 4.0 / 3.0 * kPi * a * a * a;
    case BodyShape::Box:
      return 8.0 * a * b * c;
    case BodyShape::Capsule:
      return kPi * a * a * 2.0 * b + 4.0 / 3.0 * kPi * a * a * a;
    case BodyShape::Cylinder:
      return kPi * a * a * 2.0 * b;
    case BodyShape::OpenBox:
      return 2.0 * (a + t) * (2.0 * b + t) * 2.0 * (c + t) - 8.0 * a * b * c;
    case BodyShape::Tank:
      return 8.0 * (a + t) * (b + t) * (c + t) - 8.0 * a * b * c;
    case BodyShape::Bowl: {
      // The hemispherical shell and the half torus of the rounded rim (tube radius t/2 about radius a + t/2).
      const double m = a + 0.5 * t;
      return 2.0 / 3.0 * kPi * ((a + t) * (a + t) * (a + t) - a * a * a) + kPi * kPi * m * t * t / 4.0;
    }
    case BodyShape::Mesh:
      return mesh ? mesh->volume() : 0.0;
  }
  return 0.0;
}

const std::vector<std::string>& shapeNames() {
  static const std::vector<std::string> names = {"plane",    "sphere", "box",  "capsule", "cylinder",
                                                 "open_box", "bowl",   "tank", "mesh"};
  return names;
}

const char* shapeName(BodyShape s) {
  return shapeNames()[std::size_t(s)].c_str();
}

namespace {

// Lattice centres within spacing/2 of the surface, projected onto it.
std::vector<SurfaceSample> slabSamples(const ShapeGeometry& g, float s) {
  const glm::vec3 half = g.bounds() + s;
  // An irrational offset keeps lattice centres off the planes of axis-aligned faces.
  const glm::vec3 offset = s * glm::vec3(0.3183099f, 0.2763932f, 0.4142136f);
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = int(std::ceil(2.0f * half[a] / s)) + 1;
  std::vector<SurfaceSample> out;
  const float hn = 0.25f * s;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        glm::vec3 x = -half + offset + s * glm::vec3(float(i), float(j), float(k));
        const float d = g.distance(x);
        if (!(std::abs(d) < 0.5f * s)) continue;
        for (int it = 0; it < 4; ++it) x -= g.distance(x) * g.normal(x, hn);
        out.push_back({x, g.normal(x, hn), s * s});
      }
  return out;
}

}  // namespace

std::vector<SurfaceSample> sampleSurface(const ShapeGeometry& g, float spacing) {
  std::vector<SurfaceSample> out = slabSamples(g, spacing);
  // The area: the same slab count on a lattice four times finer, each point jittered at random within its
  // cell. A regular lattice aliases with a curved surface that runs along an axis (a cylinder's side holds a
  // lattice circle count, off by percents); the jittered count is unbiased whatever the surface.
  const glm::vec3 half = g.bounds() + spacing;
  const float f = 0.25f * spacing;
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = int(std::ceil(2.0f * half[a] / f)) + 1;
  std::uint32_t state = 0x9e3779b9u;
  auto uniform = [&state] {
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return float(state >> 8) * (1.0f / 16777216.0f);
  };
  std::size_t fine = 0;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const glm::vec3 jitter(uniform(), uniform(), uniform());
        if (std::abs(g.distance(-half + f * (glm::vec3(float(i), float(j), float(k)) + jitter))) < 0.5f * f)
          ++fine;
      }
  if (!out.empty() && fine > 0) {
    const float area = float(double(fine) * f * f / double(out.size()));
    for (SurfaceSample& p : out) p.area = area;
  }
  return out;
}

}  // namespace eddy
