// Triangle-mesh bodies (sim/bodies/mesh.h): the lattice distance of an icosphere and of a box mesh against
// the analytic sphere and box, the sign at random points, the shipped torus's volume against the torus and
// its polygon, the L-block's inside, the scene syntax, and bad input (missing file, no faces, an index out of
// range, an open mesh), each naming bodies[0].file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "sim/bodies/bodies.h"
#include "sim/bodies/body_system.h"
#include "sim/bodies/mesh.h"

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An icosphere of radius r: the icosahedron's faces split in four `levels` times, vertices pushed onto the
// sphere (so the mesh is inscribed), wound outward.
ObjMesh icosphere(int levels, float r) {
  const float g = 0.5f * (1.0f + std::sqrt(5.0f));
  ObjMesh m;
  m.vertices = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  m.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> middle;
    auto mid = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      const auto it = middle.find(key);
      if (it != middle.end()) return it->second;
      m.vertices.push_back(0.5f * (m.vertices[std::size_t(a)] + m.vertices[std::size_t(b)]));
      return middle[key] = int(m.vertices.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& t : m.triangles) {
      const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  for (glm::vec3& v : m.vertices) v = r * glm::normalize(v);
  return m;
}

ObjMesh boxMesh(glm::vec3 e) {
  ObjMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back({(k & 1) ? e.x : -e.x, (k & 2) ? e.y : -e.y, (k & 4) ? e.z : -e.z});
  // Two triangles per face, wound outward.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

float boxDistance(glm::vec3 p, glm::vec3 e) {
  const glm::vec3 q = glm::abs(p) - e;
  return glm::length(glm::max(q, glm::vec3(0.0f))) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0f);
}

std::string writeObj(const std::string& name, const ObjMesh& m, std::size_t skipFace = std::size_t(-1)) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream out(path);
  out << "# written by mesh_test\n";
  for (const glm::vec3& v : m.vertices) out << "v " << v.x << " " << v.y << " " << v.z << "\n";
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    if (t != skipFace)
      out << "f " << m.triangles[t][0] + 1 << " " << m.triangles[t][1] + 1 << " " << m.triangles[t][2] + 1
          << "\n";
  return path;
}

std::string writeText(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

SceneBodies meshBody(const std::string& file, const std::string& scene, double scale = 1.0) {
  return readBodies(nlohmann::json::array({{{"type", "mesh"}, {"file", file}, {"scale", scale}}}), scene);
}

// The error readBodies throws for one mesh body, or "" when it throws none.
std::string error(const std::string& file, const std::string& scene = "/nowhere/scene.json") {
  try {
    meshBody(file, scene);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Max |lattice - analytic| over random points: near the surface (|analytic| < band) and anywhere in the
// lattice's box; outside that box, against the mesh's exact distance: how much less it is (never: the
// distance to the box plus the value on it bounds the distance from above, up to the lattice's error on the
// box) and how much more it is than the exact distance plus |p - q|, the distance to the box (its
// over-estimate is at most |p - q| on top of the lattice's error on the box).
struct Errors {
  double nearSurface = 0.0, inBox = 0.0, exact = 0.0, outsideUnder = 0.0, outsideOver = 0.0;
  int signChecks = 0, wrongSigns = 0, outside = 0;
};
template <typename Truth>
Errors compare(const MeshSdf& sdf, Truth truth, float reach, float band, float signMargin) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-reach, reach);
  Errors e;
  for (int n = 0; n < 20000; ++n) {
    const glm::vec3 p(u(rng), u(rng), u(rng));
    const double t = truth(p), d = sdf.distance(p);
    const glm::vec3 q = glm::clamp(p, sdf.grid().origin(), sdf.grid().geometry().extentMax());
    if (q == p) {
      e.inBox = std::max(e.inBox, std::abs(d - t));
      if (std::abs(t) < band) e.nearSurface = std::max(e.nearSurface, std::abs(d - t));
    } else {
      ++e.outside;
      const double exact = sdf.exactDistance(p);
      e.outsideUnder = std::max(e.outsideUnder, exact - d);
      e.outsideOver = std::max(e.outsideOver, d - exact - glm::length(p - q));
    }
    if (n < 2000) e.exact = std::max(e.exact, std::abs(double(sdf.exactDistance(p)) - t));
    if (std::abs(t) > signMargin) {
      ++e.signChecks;
      if ((d < 0.0) != (t < 0.0)) ++e.wrongSigns;
    }
  }
  return e;
}

TEST(Mesh, IcosphereDistanceMatchesTheSphere) {
  const float r = 0.5f;
  const ObjMesh m = icosphere(3, r);
  ASSERT_EQ(m.triangles.size(), 1280u);
  const MeshSdf sdf(m, "icosphere", "test.json", "bodies[0].file");
  // The inscribed polyhedron lies up to `sag` inside the sphere: r minus the nearest face plane's distance.
  double sag = 0.0;
  for (const auto& t : m.triangles) {
    const glm::dvec3 a(m.vertices[std::size_t(t[0])]), b(m.vertices[std::size_t(t[1])]),
        c(m.vertices[std::size_t(t[2])]);
    sag = std::max(sag, r - std::abs(glm::dot(a, glm::normalize(glm::cross(b - a, c - a)))));
  }
  const float h = sdf.grid().spacing();
  const Errors e = compare(
      sdf, [&](glm::vec3 p) { return glm::length(p) - r; }, 0.8f, 2.0f * h, 3.0f * float(sag));
  std::printf(
      "[ mesh ] icosphere r = %.2f (1280 triangles, polygon sag %.5f m), lattice %dx%dx%d, h = %.5f m:\n"
      "         |lattice - sphere| <= %.5f m (%.3f h) within 2h of the surface, %.5f m (%.3f h) anywhere in\n"
      "         the lattice's box; |exact - sphere| <= %.5f m; sign wrong at %d of %d points beyond 3 sag;\n"
      "         %d points outside the box: under-estimate <= %.1g m, over-estimate <= |p - q| + %.5f m\n",
      r, sag, sdf.grid().nx(), sdf.grid().ny(), sdf.grid().nz(), h, e.nearSurface, e.nearSurface / h, e.inBox,
      e.inBox / h, e.exact, e.wrongSigns, e.signChecks, e.outside, e.outsideUnder, e.outsideOver);
  EXPECT_NEAR(h, 2.0f * r / 64.0f, 0.01f * h);
  // The exact mesh distance differs from the sphere's by at most the sag; the lattice adds its trilinear
  // error (h^2 / (8 r) per axis for a sphere, and more towards the centre, where the distance has a kink).
  EXPECT_LE(e.exact, sag + 1e-6);
  EXPECT_LE(e.nearSurface, sag + 0.1 * h);
  EXPECT_LE(e.inBox, sag + 0.5 * h);
  EXPECT_GT(e.outside, 1000);
  EXPECT_LE(e.outsideUnder, 1e-5);
  EXPECT_LE(e.outsideOver, 0.5 * h);
  EXPECT_EQ(e.wrongSigns, 0);
  EXPECT_NEAR(sdf.volume(), 4.0 / 3.0 * kPi * r * r * r, 0.02 * 4.0 / 3.0 * kPi * r * r * r);
  // The same mesh through an OBJ file.
  const ObjMesh read = readObj(writeObj("eddy-mesh-test-icosphere.obj", m), "test.json", "bodies[0].file");
  EXPECT_EQ(read.vertices.size(), m.vertices.size());
  EXPECT_EQ(read.triangles.size(), m.triangles.size());
}

TEST(Mesh, BoxDistanceMatchesTheBox) {
  const glm::vec3 half(0.3f, 0.2f, 0.4f);
  const MeshSdf sdf(boxMesh(half), "box", "test.json", "bodies[0].file");
  const float h = sdf.grid().spacing();
  const Errors e = compare(
      sdf, [&](glm::vec3 p) { return boxDistance(p, half); }, 0.6f, 2.0f * h, 0.5f * h);
  std::printf(
      "[ mesh ] box (0.3, 0.2, 0.4), h = %.5f m: |lattice - box| <= %.5f m (%.3f h) within 2h of the "
      "surface,\n         %.5f m (%.3f h) anywhere in the lattice's box; |exact - box| <= %.2g m; sign wrong "
      "at %d of %d points;\n         %d outside the box: under-estimate <= %.1g m, over-estimate <= "
      "|p - q| + %.5f m\n",
      h, e.nearSurface, e.nearSurface / h, e.inBox, e.inBox / h, e.exact, e.wrongSigns, e.signChecks,
      e.outside, e.outsideUnder, e.outsideOver);
  EXPECT_LE(e.exact, 1e-6);
  // Trilinear interpolation is exact where the distance is linear; it errs across the creases of the
  // interior's medial planes and around the rounded outside of edges and corners.
  EXPECT_LE(e.nearSurface, 0.3 * h);
  EXPECT_LE(e.inBox, 0.5 * h);
  EXPECT_LE(e.outsideUnder, 1e-5);
  EXPECT_LE(e.outsideOver, 0.5 * h);
  EXPECT_EQ(e.wrongSigns, 0);
  EXPECT_NEAR(sdf.volume(), 8.0 * 0.3 * 0.2 * 0.4, 1e-6);
  EXPECT_NEAR(sdf.bounds().x, 0.3f, 1e-6f);
  // Wound inside out, it is turned outward: the same distances.
  ObjMesh inverted = boxMesh(half);
  for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
  const MeshSdf flipped(inverted, "box", "test.json", "bodies[0].file");
  EXPECT_NEAR(flipped.volume(), sdf.volume(), 1e-9);
  EXPECT_LT(flipped.distance(glm::vec3(0.0f)), -0.19f);
  EXPECT_NEAR(flipped.distance(glm::vec3(0.5f, 0.0f, 0.0f)), 0.2f, 1e-3f);
}

TEST(Mesh, TorusVolumeMatchesThePolygonizedTorus) {
  const SceneBodies s = meshBody("torus.obj", std::string(EDDY_ASSET_DIR) + "/meshes/scene.json");
  ASSERT_EQ(s.bodies.size(), 1u);
  const ShapeGeometry& g = s.bodies[0].geometry;
  const double R = 0.2, r = 0.07, N = 48, M = 24;
  const double torus = 2.0 * kPi * kPi * R * r * r;
  // The 48 x 24 polyhedron with its vertices on the torus: N sin(2 pi/N) M sin(2 pi/M) / (2 pi)^2 of it.
  const double polygon =
      torus * N * std::sin(2.0 * kPi / N) * M * std::sin(2.0 * kPi / M) / (4.0 * kPi * kPi);
  std::printf("[ mesh ] torus.obj: volume %.6e m^3, polygon %.6e, torus 2 pi^2 R r^2 = %.6e (%.2f%%)\n",
              g.volume(), polygon, torus, 100.0 * (g.volume() / torus - 1.0));
  EXPECT_NEAR(g.volume(), polygon, 1e-5 * polygon);
  EXPECT_NEAR(g.volume(), torus, 0.015 * torus);
  EXPECT_NEAR(g.bounds().x, R + r, 1e-4);
  EXPECT_NEAR(g.bounds().y, r, 1e-4);
  // The tube is solid, the hole and the axis fluid.
  EXPECT_LT(g.distance(glm::vec3(float(R), 0.0f, 0.0f)), -0.06f);
  EXPECT_NEAR(g.distance(glm::vec3(0.0f)), R - r, 1e-3);
  EXPECT_NEAR(g.distance(glm::vec3(0.0f, 0.0f, 0.4f)), 0.4 - R - r, 1e-3);
  // Scaled: the volume by the cube, the distance by the scale.
  const SceneBodies big = meshBody("torus.obj", std::string(EDDY_ASSET_DIR) + "/meshes/scene.json", 2.0);
  EXPECT_NEAR(big.bodies[0].geometry.volume(), 8.0 * g.volume(), 1e-6 * g.volume());
  EXPECT_NEAR(big.bodies[0].geometry.distance(glm::vec3(0.0f)), 2.0 * (R - r), 2e-3);
  // The body's view carries the lattice for the renderer.
  const BodyView v = s.bodies[0].view();
  EXPECT_EQ(v.shape, BodyShape::Mesh);
  EXPECT_EQ(v.sdf, &g.mesh->grid());
  EXPECT_NE(v.sdfId, big.bodies[0].view().sdfId);
  // The surface sampling the body system fits its flow on: about the torus's area 4 pi^2 R r.
  double area = 0.0;
  for (const SurfaceSample& p : sampleSurface(g, 0.02f)) area += p.area;
  EXPECT_NEAR(area, 4.0 * kPi * kPi * R * r, 0.05 * 4.0 * kPi * kPi * R * r);
}

// The body system fits its no-through flow on a mesh body as on any shape: collocation points on the
// torus, sources inside its tube.
TEST(Mesh, TheBodySystemLoadsAMeshBody) {
  SceneBodies s = meshBody("torus.obj", std::string(EDDY_ASSET_DIR) + "/meshes/scene.json");
  BodySystem system;
  system.load(std::move(s), 0.03f);
  const BodyBoundary& b = system.boundary(0);
  const ShapeGeometry& g = system.bodies()[0].geometry;
  std::printf("[ mesh ] torus in the body system at spacing 0.03 m: %zu collocation points, %zu sources\n",
              b.collocationCount(), b.sources.size());
  EXPECT_GT(b.collocationCount(), 200u);
  for (const SurfaceSample& c : b.collocation) EXPECT_LT(std::abs(g.distance(c.position)), 2e-3f);
  for (const glm::vec3& q : b.sources) EXPECT_LT(g.distance(q), 0.0f);
}

// Mass properties from the triangles (divergence theorem) against the L-block's closed form: two boxes, the
// vertical arm x in [-0.15, -0.03], y in [-0.15, 0.15] and the horizontal one x in [-0.03, 0.15], y in
// [-0.15, -0.03], both 0.16 deep, combined by parallel axes about their common centroid.
TEST(Mesh, LBlockMassPropertiesMatchItsTwoBoxes) {
  const SceneBodies s = meshBody(std::string(EDDY_ASSET_DIR) + "/meshes/l-block.obj", "scene.json");
  const ShapeGeometry::MassProperties m = s.bodies[0].geometry.massProperties();
  struct Part {
    glm::dvec3 lo, hi;
  };
  const Part parts[2] = {{{-0.15, -0.15, -0.08}, {-0.03, 0.15, 0.08}},
                         {{-0.03, -0.15, -0.08}, {0.15, -0.03, 0.08}}};
  double volume = 0.0;
  glm::dvec3 centroid(0.0);
  for (const Part& p : parts) {
    const glm::dvec3 e = p.hi - p.lo;
    volume += e.x * e.y * e.z;
    centroid += e.x * e.y * e.z * 0.5 * (p.lo + p.hi);
  }
  centroid /= volume;
  glm::dmat3 inertia(0.0);
  for (const Part& p : parts) {
    const glm::dvec3 e = p.hi - p.lo, d = 0.5 * (p.lo + p.hi) - centroid;
    const double v = e.x * e.y * e.z;
    glm::dmat3 own(0.0);
    own[0][0] = v * (e.y * e.y + e.z * e.z) / 12.0;
    own[1][1] = v * (e.x * e.x + e.z * e.z) / 12.0;
    own[2][2] = v * (e.x * e.x + e.y * e.y) / 12.0;
    inertia += own + v * (glm::dot(d, d) * glm::dmat3(1.0) - glm::outerProduct(d, d));
  }
  EXPECT_NEAR(m.volume, volume, 1e-9);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(m.centroid[a], centroid[a], 1e-7) << a;
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(m.inertia[a][b], inertia[a][b], 1e-9) << a << b;
  }
  std::printf("l-block: centroid (%.5f, %.5f, %.5f) m, inertia diag (%.4e, %.4e, %.4e), xy %.4e m^5\n",
              m.centroid.x, m.centroid.y, m.centroid.z, m.inertia[0][0], m.inertia[1][1], m.inertia[2][2],
              m.inertia[0][1]);
}

// A spinning L-block in vacuum turns about its centroid, which is off its origin: the centroid stays put
// while the origin circles it, and the angular momentum is kept.
TEST(Mesh, SpinningLBlockTurnsAboutItsCentroid) {
  BodySystem system;
  system.load(
      readBodies(nlohmann::json::array({{{"type", "mesh"},
                                         {"file", std::string(EDDY_ASSET_DIR) + "/meshes/l-block.obj"},
                                         {"motion", "dynamic"},
                                         {"density", 700.0},
                                         {"angular_velocity", {0.5, 0.2, 4.0}}}}),
                 "scene.json"),
      0.04f);
  BodyMotionSettings s;
  s.gravity = glm::vec3(0.0f);
  s.ambientDensity = 0.0;
  const UniformGrid<float> none;
  const glm::vec3 c0 = system.centroid(0);
  const glm::vec3 L0 = system.inertia(0) * system.bodies()[0].angularVelocity;
  float drift = 0.0f, swing = 0.0f, worstL = 0.0f;
  for (int n = 0; n < 2000; ++n) {
    system.advance(0.001, s, none);
    drift = std::max(drift, glm::length(system.centroid(0) - c0));
    swing = std::max(swing, glm::length(system.bodies()[0].position));  // it starts at the world origin
    const glm::vec3 L = system.inertia(0) * system.bodies()[0].angularVelocity;
    worstL = std::max(worstL, glm::length(L - L0) / glm::length(L0));
  }
  std::printf(
      "spinning l-block, 2 s: centroid moved %.2e m, origin up to %.4f m from where it started, |dL|/|L0| "
      "%.2e\n",
      drift, swing, worstL);
  EXPECT_LT(drift, 1e-5f);
  EXPECT_GT(swing, 0.09f);  // the origin, 0.048 m from the centroid, swings round it (measured 0.095 m)
  EXPECT_LT(worstL, 3e-5f);
}

TEST(Mesh, LBlockIsNonConvexAndClosed) {
  const SceneBodies s = meshBody(std::string(EDDY_ASSET_DIR) + "/meshes/l-block.obj", "scene.json");
  const ShapeGeometry& g = s.bodies[0].geometry;
  EXPECT_NEAR(g.volume(), (0.3 * 0.12 + 0.18 * 0.12) * 0.16, 1e-7);
  // Inside both arms and their corner; the notch between the arms is fluid.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int inside = 0;
  for (int n = 0; n < 2000; ++n) {
    // Points at least 0.01 m inside the solid: in one of the arms' boxes, shrunk by 0.01.
    const bool horizontal = n % 2 == 0;
    const glm::vec3 lo(-0.14f, -0.14f, -0.07f);
    const glm::vec3 hi = horizontal ? glm::vec3(0.14f, -0.04f, 0.07f) : glm::vec3(-0.04f, 0.14f, 0.07f);
    const glm::vec3 p = lo + (hi - lo) * glm::vec3(u(rng), u(rng), u(rng));
    inside += g.distance(p) < 0.0f;
  }
  EXPECT_EQ(inside, 2000);
  EXPECT_NEAR(g.distance(glm::vec3(0.06f, 0.06f, 0.0f)), 0.09f, 2e-3f);     // in the notch, nearest the arms
  EXPECT_NEAR(g.distance(glm::vec3(-0.09f, -0.09f, 0.0f)), -0.06f, 2e-3f);  // the corner's centre
}

TEST(Mesh, BodiesOfOneMeshShareItsLattice) {
  const std::string scene = std::string(EDDY_ASSET_DIR) + "/meshes/scene.json";
  const SceneBodies s = readBodies(nlohmann::json::array({{{"type", "mesh"}, {"file", "torus.obj"}},
                                                          {{"type", "mesh"},
                                                           {"file", "torus.obj"},
                                                           {"position", {1.0, 0.0, 0.0}},
                                                           {"motion", "dynamic"},
                                                           {"density", 500.0}}}),
                                   scene);
  ASSERT_EQ(s.bodies.size(), 2u);
  EXPECT_EQ(s.bodies[0].geometry.mesh.get(), s.bodies[1].geometry.mesh.get());
  EXPECT_NEAR(s.bodies[1].mass(), 500.0 * s.bodies[0].geometry.volume(), 1e-9);
  const Body copy = s.bodies[1];
  EXPECT_EQ(copy.geometry.mesh.get(), s.bodies[0].geometry.mesh.get());
  EXPECT_LT(copy.distance(glm::vec3(1.2f, 0.0f, 0.0f)), -0.06f);
}

TEST(Mesh, ObjFormsAreRead) {
  // v/vt/vn, v//vn and v/vt, negative (relative) indices, a quad, and lines of other kinds.
  const std::string text =
      "# a tetrahedron\no tet\nmtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
      "usemtl x\ns off\nf 1/1/1 3/1/1 2/1/1\nf 1//1 2//1 4//1\nf -3/1 -2/1 -1/1\nf 1 4 3\n";
  const ObjMesh m = parseObj(text, "tet.obj", "test.json", "bodies[0].file");
  ASSERT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.triangles[2], (std::array<int, 3>{1, 2, 3}));
  const MeshSdf sdf(m, "tet.obj", "test.json", "bodies[0].file");
  EXPECT_NEAR(sdf.volume(), 1.0 / 6.0, 1e-7);
  EXPECT_LT(sdf.distance(glm::vec3(0.1f)), 0.0f);
  // A quad is two triangles.
  const ObjMesh q = parseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "q.obj", "t", "f");
  EXPECT_EQ(q.triangles.size(), 2u);
}

TEST(Mesh, BadInputNamesTheField) {
  const std::string field = "bodies[0].file";
  // Missing: every path tried is named.
  const std::string missing = error("no-such-mesh.obj", "/nowhere/scene.json");
  EXPECT_NE(missing.find(field), std::string::npos) << missing;
  EXPECT_NE(missing.find("/nowhere/no-such-mesh.obj"), std::string::npos) << missing;
  EXPECT_NE(missing.find("not found"), std::string::npos) << missing;
  // No faces.
  const std::string none = error(writeText("eddy-mesh-test-nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  EXPECT_NE(none.find(field), std::string::npos) << none;
  EXPECT_NE(none.find("no triangles"), std::string::npos) << none;
  // An index out of range, with its line.
  const std::string range =
      error(writeText("eddy-mesh-test-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"));
  EXPECT_NE(range.find(field), std::string::npos) << range;
  EXPECT_NE(range.find("line 4"), std::string::npos) << range;
  EXPECT_NE(range.find("out of range"), std::string::npos) << range;
  const std::string relative =
      error(writeText("eddy-mesh-test-relative.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n"));
  EXPECT_NE(relative.find("out of range"), std::string::npos) << relative;
  const std::string zero =
      error(writeText("eddy-mesh-test-zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"));
  EXPECT_NE(zero.find("index 0"), std::string::npos) << zero;
  const std::string number = error(writeText("eddy-mesh-test-number.obj", "v 0 0 nan\n"));
  EXPECT_NE(number.find("finite"), std::string::npos) << number;
  // Open: the icosphere with one face removed.
  const std::string open = error(writeObj("eddy-mesh-test-open.obj", icosphere(3, 0.5f), 17));
  EXPECT_NE(open.find(field), std::string::npos) << open;
  EXPECT_NE(open.find("not closed (watertight)"), std::string::npos) << open;
  EXPECT_NE(open.find("3 edges belong to one triangle only"), std::string::npos) << open;
  // Inconsistently wound: one face of the box turned over.
  ObjMesh box = boxMesh(glm::vec3(0.1f));
  std::swap(box.triangles[3][1], box.triangles[3][2]);
  const std::string wound = error(writeObj("eddy-mesh-test-wound.obj", box));
  EXPECT_NE(wound.find("not consistently oriented"), std::string::npos) << wound;
  // A directory is not a mesh.
  const std::string dir = error(std::filesystem::temp_directory_path().string());
  EXPECT_NE(dir.find("directory"), std::string::npos) << dir;
  const std::string device = error("/dev/zero");
  EXPECT_NE(device.find("not a regular file"), std::string::npos) << device;
  std::printf("[ mesh ] errors:\n  %s\n  %s\n  %s\n  %s\n", missing.c_str(), none.c_str(), range.c_str(),
              open.c_str());
}

TEST(Mesh, FileIsFoundBesideTheSceneThenInTheCurrentDirectory) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "eddy-mesh-test-scene";
  fs::create_directories(dir / "meshes");
  writeObj("eddy-mesh-test-scene/meshes/box.obj", boxMesh(glm::vec3(0.1f)));
  const SceneBodies s = meshBody("meshes/box.obj", (dir / "scene.json").string());
  EXPECT_NEAR(s.bodies[0].geometry.volume(), 0.008, 1e-9);
  // Not beside the scene: the current directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const SceneBodies here = meshBody("meshes/box.obj", "/nowhere/scene.json");
  fs::current_path(cwd);
  EXPECT_NEAR(here.bodies[0].geometry.volume(), 0.008, 1e-9);
}

}  // namespace
}  // namespace eddy
