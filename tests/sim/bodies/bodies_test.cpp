// Solid bodies: the shapes' signed distances against their closed forms, the no-through fit against the
// potential flow past a sphere, the added mass against 1/2 rho V, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "sim/bodies/body_system.h"

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

SceneBodies oneBody(const nlohmann::json& body) {
  return readBodies(nlohmann::json::array({body}), "test.json");
}

TEST(Shapes, DistancesMatchTheirClosedForms) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  ShapeGeometry sphere{BodyShape::Sphere, glm::vec3(0.3f), 0.0f};
  ShapeGeometry box{BodyShape::Box, glm::vec3(0.2f, 0.3f, 0.4f), 0.0f};
  for (int i = 0; i < 1000; ++i) {
    const glm::vec3 p(u(rng), u(rng), u(rng));
    EXPECT_NEAR(sphere.distance(p), glm::length(p) - 0.3f, 1e-6f);
    // Box: outside, the distance to the nearest point of the box; inside, minus the nearest face's.
    const glm::vec3 e = box.size, q = glm::clamp(p, -e, e);
    const glm::vec3 a = glm::abs(p);
    const bool inside = a.x <= e.x && a.y <= e.y && a.z <= e.z;
    const float exact = inside ? -std::min({e.x - a.x, e.y - a.y, e.z - a.z}) : glm::length(p - q);
    EXPECT_NEAR(box.distance(p), exact, 1e-6f);
  }
  // The containers' fluid side includes their inside: the centre of the cavity is fluid.
  for (BodyShape s : {BodyShape::OpenBox, BodyShape::Tank, BodyShape::Bowl}) {
    ShapeGeometry c{s, glm::vec3(0.3f), 0.05f};
    EXPECT_GT(c.distance(glm::vec3(0.0f, s == BodyShape::Bowl ? -0.15f : 0.0f, 0.0f)), 0.1f) << shapeName(s);
    EXPECT_LT(c.distance(glm::vec3(0.0f, -0.325f, 0.0f)), 0.0f) << shapeName(s);  // in the floor
  }
}

TEST(Shapes, SampledSurfaceAreaAndVolumeMatchTheShape) {
  struct Case {
    ShapeGeometry g;
    double area;
  };
  const double r = 0.25;
  const std::vector<Case> cases = {
      {{BodyShape::Sphere, glm::vec3(0.25f), 0.0f}, 4.0 * kPi * r * r},
      {{BodyShape::Box, glm::vec3(0.2f, 0.1f, 0.3f), 0.0f}, 8.0 * (0.2 * 0.1 + 0.1 * 0.3 + 0.2 * 0.3)},
      {{BodyShape::Cylinder, glm::vec3(0.2f, 0.3f, 0.2f), 0.0f}, 2.0 * kPi * 0.2 * 0.6 + 2.0 * kPi * 0.04},
      {{BodyShape::Capsule, glm::vec3(0.1f, 0.2f, 0.1f), 0.0f}, 2.0 * kPi * 0.1 * 0.4 + 4.0 * kPi * 0.01},
  };
  for (const Case& c : cases) {
    const std::vector<SurfaceSample> s = sampleSurface(c.g, 0.02f);
    double area = 0.0, offSurface = 0.0, normalError = 0.0;
    for (const SurfaceSample& p : s) {
      area += p.area;
      offSurface = std::max(offSurface, double(std::abs(c.g.distance(p.position))));
      normalError = std::max(normalError, double(std::abs(glm::length(p.normal) - 1.0f)));
    }
    EXPECT_NEAR(area / c.area, 1.0, 0.01) << shapeName(c.g.shape);
    EXPECT_LT(offSurface, 1e-4) << shapeName(c.g.shape);
    EXPECT_LT(normalError, 1e-4) << shapeName(c.g.shape);
  }
  std::mt19937 rng(5);
  // Volumes by counting lattice points inside, against the closed forms.
  for (const ShapeGeometry& g : {ShapeGeometry{BodyShape::Bowl, glm::vec3(0.3f), 0.06f},
                                 ShapeGeometry{BodyShape::OpenBox, glm::vec3(0.3f, 0.2f, 0.25f), 0.05f},
                                 ShapeGeometry{BodyShape::Tank, glm::vec3(0.3f, 0.2f, 0.25f), 0.05f},
                                 ShapeGeometry{BodyShape::Capsule, glm::vec3(0.1f, 0.2f, 0.1f), 0.0f}}) {
    // Stratified: one random point in each lattice cell, so that faces along the lattice do not alias.
    const float h = 0.004f;
    const glm::vec3 b = g.bounds() + h;
    std::uniform_real_distribution<float> cell(0.0f, h);
    std::size_t inside = 0;
    for (int k = 0; k * h < 2.0f * b.z; ++k)
      for (int j = 0; j * h < 2.0f * b.y; ++j)
        for (int i = 0; i * h < 2.0f * b.x; ++i) {
          const glm::vec3 x =
              -b + h * glm::vec3(float(i), float(j), float(k)) + glm::vec3(cell(rng), cell(rng), cell(rng));
          inside += g.distance(x) < 0.0f;
        }
    EXPECT_NEAR(double(inside) * h * h * h / g.volume(), 1.0, 0.01) << shapeName(g.shape);
  }
}

// A sphere of radius R in a uniform stream U: potential flow gives u . n = 0 on the sphere and a slip of
// 1.5 U sin(theta) there, 1.5 U at the equator.
TEST(BodyFlow, SphereInAUniformStreamIsPotentialFlow) {
  const float radius = 0.25f, spacing = 0.03f;
  BodySystem bodies;
  bodies.load(oneBody({{"type", "sphere"}, {"radius", radius}}), spacing);
  const glm::vec3 stream(1.0f, 0.0f, 0.0f);
  std::vector<glm::vec3> none(bodies.collocationPoints().size(), glm::vec3(0.0f));
  bodies.solve(none, stream);
  // Off the collocation points: a Fibonacci lattice of 4000 points on spheres just outside the surface.
  const int count = 4000;
  // Near the surface every source is summed; beyond 2.5 reaches (here about 0.6 m) the equivalent sources
  // of the far field stand in.
  for (float gap : {0.25f * spacing, spacing, 0.5f, 1.0f}) {
    const float rr = radius + gap;
    std::vector<glm::vec3> at(count), normal(count), u(count, stream);
    for (int i = 0; i < count; ++i) {
      const float z = 1.0f - 2.0f * (float(i) + 0.5f) / float(count), s = std::sqrt(1.0f - z * z);
      const float phi = float(i) * 2.39996323f;
      normal[i] = glm::vec3(s * std::cos(phi), s * std::sin(phi), z);
      at[i] = rr * normal[i];
    }
    bodies.addVelocity(at, u);
    double flux = 0.0, maxNormal = 0.0, slipError = 0.0;
    for (int i = 0; i < count; ++i) {
      const double un = glm::dot(u[i], normal[i]);
      flux += un * 4.0 * kPi * rr * rr / count;
      // Potential flow at radius r: u_r = U cos(t) (1 - R^3/r^3), u_t = -U sin(t) (1 + R^3 / (2 r^3)).
      const double c = glm::dot(stream, normal[i]), ratio = std::pow(radius / rr, 3.0);
      maxNormal = std::max(maxNormal, std::abs(un - c * (1.0 - ratio)));
      const glm::vec3 tangential = u[i] - float(un) * normal[i];
      const double exact = std::sqrt(std::max(0.0, 1.0 - c * c)) * (1.0 + 0.5 * ratio);
      slipError = std::max(slipError, std::abs(glm::length(tangential) - exact));
    }
    EXPECT_LT(std::abs(flux), 0.01 * kPi * radius * radius) << "gap " << gap;
    EXPECT_LT(maxNormal, 0.01) << "gap " << gap;
    EXPECT_LT(slipError, 0.01) << "gap " << gap;
    std::printf(
        "[ measured ] sphere in a stream, %zu collocation points, gap %.4f m: flux %.2e of U pi R^2, "
        "max |u.n - exact| %.2e U, max |slip - exact| %.2e U\n",
        bodies.collocationPoints().size(), gap, std::abs(flux) / (kPi * radius * radius), maxNormal,
        slipError);
  }
}

// A sphere just above the plane in a stream along it: a static sphere's fit holds its images, a kinematic
// one (at rest) is coupled to them by sweeps; both leave no flow through the sphere or the plane, and agree.
TEST(BodyFlow, SphereBesideThePlaneHasNoFlowThroughEither) {
  const glm::vec3 stream(1.0f, 0.0f, 0.0f);
  std::vector<std::vector<glm::vec3>> fields;
  std::vector<glm::vec3> probes;
  for (int i = 0; i < 2000; ++i) {  // on the sphere (radius 0.2 at height 0.25) and on the plane below it
    const float z = 1.0f - 2.0f * (float(i) + 0.5f) / 1000.0f, s = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = float(i) * 2.39996323f;
    probes.push_back(i < 1000
                         ? glm::vec3(0, 0.25f, 0) + 0.2f * glm::vec3(s * std::cos(phi), z, s * std::sin(phi))
                         : glm::vec3(0.6f * std::cos(phi) * std::sqrt(float(i - 1000) / 1000.0f), 0.0f,
                                     0.6f * std::sin(phi) * std::sqrt(float(i - 1000) / 1000.0f)));
  }
  for (const char* motion : {"static", "kinematic"}) {
    BodySystem bodies;
    bodies.load(
        readBodies(
            nlohmann::json::array(
                {{{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 1, 0}}},
                 {{"type", "sphere"}, {"radius", 0.2}, {"position", {0, 0.25, 0}}, {"motion", motion}}}),
            "test.json"),
        0.03f);
    EXPECT_EQ(bodies.boundary(0).imaged, std::string(motion) == "static");
    std::vector<glm::vec3> none(bodies.collocationPoints().size(), glm::vec3(0.0f));
    bodies.solve(none, stream);
    std::vector<glm::vec3> u(probes.size(), stream);
    bodies.addVelocity(probes, u);
    double sphere = 0.0, plane = 0.0;
    for (std::size_t i = 0; i < probes.size(); ++i) {
      if (i < 1000)
        sphere = std::max(
            sphere, double(std::abs(glm::dot(u[i], glm::normalize(probes[i] - glm::vec3(0, 0.25f, 0))))));
      else
        plane = std::max(plane, double(std::abs(u[i].y)));
    }
    std::printf(
        "[ measured ] %s sphere 0.05 m above the plane in a stream U: max |u.n| %.2e U on the sphere "
        "(on its surface, between the collocation points), %.2e U on the plane\n",
        motion, sphere, plane);
    EXPECT_LT(sphere, 0.01);
    EXPECT_LT(plane, 1e-5);
    fields.push_back(u);
  }
  double differ = 0.0;
  for (std::size_t i = 0; i < probes.size(); ++i)
    differ = std::max(differ, double(glm::length(fields[0][i] - fields[1][i])));
  std::printf("[ measured ] static (images in the fit) against kinematic (sweeps): max |du| %.2e U\n",
              differ);
  EXPECT_LT(differ, 5e-3);
}

TEST(BodyFlow, AddedMassOfASphereIsHalfItsDisplacedMass) {
  BodySystem bodies;
  bodies.load(oneBody({{"type", "sphere"}, {"radius", 0.2}, {"position", {0.3, 0.1, 0}}}), 0.025f);
  const glm::mat3 m = bodies.addedMass(0, 1000.0);
  const double half = 0.5 * 1000.0 * 4.0 / 3.0 * kPi * 0.008;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(m[a][b] / half, a == b ? 1.0 : 0.0, 0.02);
  std::printf("[ measured ] sphere added mass / (rho V / 2): %.4f %.4f %.4f\n", m[0][0] / half,
              m[1][1] / half, m[2][2] / half);
}

TEST(Bodies, BadInputNamesTheFieldAndTheAllowedRange) {
  auto message = [](const nlohmann::json& body) {
    try {
      oneBody(body);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"type", "sphere"}, {"radius", 0}}).find("bodies[0].radius"), std::string::npos);
  EXPECT_NE(message({{"type", "sphere"}, {"radius", -1}}).find("> 0"), std::string::npos);
  EXPECT_NE(message({{"type", "box"}, {"half_extents", {0.1, 0, 0.1}}}).find("bodies[0].half_extents"),
            std::string::npos);
  EXPECT_NE(message({{"type", "cone"}}).find("bodies[0].type"), std::string::npos);
  EXPECT_NE(message({{"type", "sphere"}, {"radius", 0.1}, {"motion", "flying"}}).find("bodies[0].motion"),
            std::string::npos);
  EXPECT_NE(message({{"type", "sphere"}, {"radius", 0.1}, {"motion", "dynamic"}}).find("bodies[0].density"),
            std::string::npos);
  EXPECT_NE(
      message(
          {{"type", "bowl"}, {"radius", 0.1}, {"thickness", 0.02}, {"motion", "dynamic"}, {"density", 500}})
          .find("bodies[0].motion"),
      std::string::npos);
  EXPECT_NE(message({{"type", "sphere"}, {"radius", 0.1}, {"colour", {1, 0, 0}}}).find("colour"),
            std::string::npos);
}

}  // namespace
}  // namespace eddy
