// Solid bodies: the shapes' signed distances against their closed forms, the no-through fit against the
// potential flow past a sphere, the added mass against 1/2 rho V, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/bodies/body_system.h"
#include "sim/world.h"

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

// The support function (the largest d . x over the solid) against the largest over a fine sampling of the
// surface, in random directions: never below it, and above it by no more than the sampling's reach.
TEST(Shapes, SupportFunctionIsTheFarthestPointOfTheSolid) {
  std::mt19937 rng(5);
  std::normal_distribution<float> g;
  const std::vector<ShapeGeometry> shapes = {{BodyShape::Sphere, glm::vec3(0.25f), 0.0f},
                                             {BodyShape::Box, glm::vec3(0.2f, 0.1f, 0.3f), 0.0f},
                                             {BodyShape::Cylinder, glm::vec3(0.2f, 0.3f, 0.2f), 0.0f},
                                             {BodyShape::Capsule, glm::vec3(0.1f, 0.2f, 0.1f), 0.0f}};
  const float spacing = 0.005f;
  for (const ShapeGeometry& shape : shapes) {
    const std::vector<SurfaceSample> surface = sampleSurface(shape, spacing);
    float worst = 0.0f;
    for (int k = 0; k < 50; ++k) {
      const glm::vec3 d = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
      float sampled = -INFINITY;
      for (const SurfaceSample& s : surface) sampled = std::max(sampled, glm::dot(s.position, d));
      const float h = shape.support(d);
      EXPECT_GE(h, sampled - 1e-5f) << shapeName(shape.shape);
      worst = std::max(worst, h - sampled);
    }
    std::printf("%s: support - sampled max at most %.2e m (samples %.3f m apart)\n", shapeName(shape.shape),
                worst, spacing);
    EXPECT_LT(worst, spacing) << shapeName(shape.shape);
  }
}

// Volume, centroid and inertia tensor of each dynamic-capable primitive against a lattice integration of its
// signed distance (the points with distance < 0 on a lattice of 1/150 of its bounding box).
TEST(Shapes, MassPropertiesMatchALatticeIntegrationOfTheSolid) {
  const std::vector<ShapeGeometry> shapes = {{BodyShape::Sphere, glm::vec3(0.25f), 0.0f},
                                             {BodyShape::Box, glm::vec3(0.2f, 0.1f, 0.3f), 0.0f},
                                             {BodyShape::Cylinder, glm::vec3(0.2f, 0.3f, 0.2f), 0.0f},
                                             {BodyShape::Capsule, glm::vec3(0.1f, 0.2f, 0.1f), 0.0f}};
  for (const ShapeGeometry& shape : shapes) {
    const glm::vec3 e = shape.bounds();
    const int n = 150;
    const glm::dvec3 step = 2.0 * glm::dvec3(e) / double(n);
    const double cell = step.x * step.y * step.z;
    double volume = 0.0;
    glm::dvec3 first(0.0);
    glm::dmat3 second(0.0);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const glm::dvec3 p = -glm::dvec3(e) + (glm::dvec3(i, j, k) + 0.5) * step;
          if (!(shape.distance(glm::vec3(p)) < 0.0f)) continue;
          volume += cell;
          first += cell * p;
          second += cell * glm::outerProduct(p, p);
        }
    const glm::dvec3 c = first / volume;
    const glm::dmat3 central = second - volume * glm::outerProduct(c, c);
    const glm::dmat3 lattice = (central[0][0] + central[1][1] + central[2][2]) * glm::dmat3(1.0) - central;
    const ShapeGeometry::MassProperties m = shape.massProperties();
    const double scale = m.inertia[0][0] + m.inertia[1][1] + m.inertia[2][2];
    std::printf("%s: volume %.6e (lattice %.6e), inertia diag %.4e %.4e %.4e (lattice %.4e %.4e %.4e)\n",
                shapeName(shape.shape), m.volume, volume, m.inertia[0][0], m.inertia[1][1], m.inertia[2][2],
                lattice[0][0], lattice[1][1], lattice[2][2]);
    EXPECT_NEAR(m.volume, volume, 5e-3 * m.volume) << shapeName(shape.shape);
    EXPECT_NEAR(glm::length(c), 0.0, 1e-3 * glm::length(glm::dvec3(e))) << shapeName(shape.shape);
    EXPECT_NEAR(glm::length(m.centroid), 0.0, 1e-12);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        EXPECT_NEAR(m.inertia[a][b], lattice[a][b], 5e-3 * scale) << shapeName(shape.shape);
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

// The flow moves a dynamic body: a small sphere in the flow ahead of a vortex ring, started with the fluid's
// velocity there, accelerates at dV/dt = (rho_f + rho_f / 2) / (rho_s + rho_f / 2) Du/Dt (Auton, Hunt &
// Prud'homme 1988; the inviscid Maxey-Riley equation), Du/Dt the fluid's acceleration, measured
// independently as that of a tracer released at the same point in the same flow without the sphere; a
// neutrally buoyant one moves with that tracer. The body's Du/Dt is the change of the flow it samples at
// the end of each step, so it starts one step late: the window starts after that step.
TEST(BodyFlow, SphereInAVortexRingsFlowAcceleratesWithTheFluidByItsDensityRatio) {
  const glm::vec3 start(0.2f, 0.05f, 0.0f);
  const double dt = 0.004;
  const int steps = 25;
  auto scene = [&](const std::string& bodies) {
    return parseScene(R"({"version": 1, "name": "ring-and-ball", "parameters": {"fluid.gravity": [0, 0, 0],
      "fluid.ambient_density": 1000, "time.dt": )" +
                          std::to_string(dt) + R"(, "time.cfl": 0, "remesh.period": 0,
      "velocity.solver": "treecode", "velocity.theta": 0.5, "walls.panel_spacing": 0.006},
      "emitters": [{"type": "vortex_ring", "center": [0, -0.3, 0], "axis": [0, 1, 0], "ring_radius": 0.3,
                    "core_radius": 0.07, "circulation": 1.0, "vortons": 1500}],
      "bodies": [)" + bodies +
                          "]}",
                      "ring-and-ball.json");
  };
  auto ball = [&](double ratio, const glm::vec3& u) {
    char text[256];
    std::snprintf(text, sizeof text,
                  R"({"type": "sphere", "radius": 0.03, "motion": "dynamic", "position": [%.9g, %.9g, %.9g],
                      "density": %.9g, "velocity": [%.9g, %.9g, %.9g]})",
                  start.x, start.y, start.z, 1000.0 * ratio, u.x, u.y, u.z);
    return scene(text);
  };
  // The fluid's acceleration at `start`: a tracer's velocity (from its positions) over the same steps.
  World fluid;
  fluid.load(scene(""));
  Tracers t;
  t.add(start);
  fluid.setTracers(t);
  std::vector<glm::dvec3> path{glm::dvec3(start)};
  for (int n = 0; n < steps; ++n) {
    fluid.step();
    path.push_back(glm::dvec3(fluid.tracers().position[0]));
  }
  const glm::dvec3 first = (path[2] - path[1]) / dt, last = (path[steps] - path[steps - 1]) / dt;
  const glm::dvec3 fluidAcceleration = (last - first) / (double(steps - 2) * dt);
  ASSERT_GT(glm::length(fluidAcceleration), 0.1);
  // The flow at `start` at t = 0 (the body at rest samples it when the world loads).
  World probe;
  probe.load(ball(1.0, glm::vec3(0.0f)));
  const glm::vec3 u0 = probe.bodies().bodies()[0].flow.velocity;
  for (double ratio : {0.5, 1.0, 2.0}) {
    World w;
    w.load(ball(ratio, u0));
    w.step();
    const glm::dvec3 v1(w.bodies().bodies()[0].velocity);
    for (int n = 1; n < steps; ++n) w.step();
    const Body& b = w.bodies().bodies()[0];
    const glm::dvec3 a = (glm::dvec3(b.velocity) - v1) / (double(steps - 1) * dt);
    const glm::dvec3 expected = 1.5 / (ratio + 0.5) * fluidAcceleration;
    const double error = glm::length(a - expected) / glm::length(expected);
    const double apart = glm::length(glm::dvec3(b.position) - path[steps]),
                 travel = glm::length(path[steps] - path[0]);
    std::printf(
        "[ measured ] sphere rho_s/rho_f = %.1f in a ring's flow: dV/dt (%.3f, %.3f, %.3f) m/s^2 against "
        "1.5 / (%.1f + 0.5) Du/Dt = (%.3f, %.3f, %.3f): error %.2f%%; %.2f%% of its travel from the "
        "tracer\n",
        ratio, a.x, a.y, a.z, ratio, expected.x, expected.y, expected.z, 100.0 * error,
        100.0 * apart / travel);
    EXPECT_LT(error, 0.05);
    if (ratio == 1.0) {
      EXPECT_LT(apart, 0.01 * travel);
    }
  }
}

// A vortex ring's core is a tube of low pressure: in its flow a light sphere is drawn towards the core and a
// heavy one is flung out, against a neutrally buoyant one, which moves as the fluid does (the same inviscid
// force; bubbles caught by vortex rings, Sridhar & Katz 1995). Each starts beside the core with the fluid's
// velocity there; its distance from the core circle (the vortons' |omega|-weighted height and radius about
// the axis) after 0.3 s is set against that at the start.
TEST(BodyFlow, LightSphereIsDrawnIntoARingsCoreAndAHeavyOneIsFlungOut) {
  auto scene = [](double ratio, const glm::vec3& u) {
    char text[1024];
    std::snprintf(text, sizeof text,
                  R"({"version": 1, "name": "capture", "parameters": {"fluid.gravity": [0, 0, 0],
      "fluid.ambient_density": 1000, "time.dt": 0.005, "time.cfl": 0, "remesh.period": 0,
      "velocity.solver": "treecode", "velocity.theta": 0.5, "walls.panel_spacing": 0.005,
      "bodies.drag": "none"},
      "emitters": [{"type": "vortex_ring", "center": [0, -0.3, 0], "axis": [0, 1, 0], "ring_radius": 0.3,
                    "core_radius": 0.07, "circulation": 1.0, "vortons": 1500}],
      "bodies": [{"type": "sphere", "radius": 0.02, "motion": "dynamic", "position": [0.38, -0.3, 0],
                  "density": %.9g, "velocity": [%.9g, %.9g, %.9g]}]})",
                  1000.0 * ratio, u.x, u.y, u.z);
    return parseScene(text, "capture.json");
  };
  auto coreDistance = [](const World& w) {
    const Vortons& v = w.vortons();
    double weight = 0.0, height = 0.0, radius = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double q = double(glm::length(v.vorticity[i])) * double(v.volume[i]);
      weight += q;
      height += q * double(v.position[i].y);
      radius += q * std::hypot(double(v.position[i].x), double(v.position[i].z));
    }
    const glm::dvec3 x(w.bodies().bodies()[0].position);
    return std::hypot(std::hypot(x.x, x.z) - radius / weight, x.y - height / weight);
  };
  World probe;
  probe.load(scene(1.0, glm::vec3(0.0f)));
  const glm::vec3 u0 = probe.bodies().bodies()[0].flow.velocity;
  double moved[3] = {0.0, 0.0, 0.0};
  const double ratios[3] = {0.1, 1.0, 5.0};
  for (int r = 0; r < 3; ++r) {
    World w;
    w.load(scene(ratios[r], u0));
    const double d0 = coreDistance(w);
    while (w.stats().time < 0.3 - 1e-9) w.step();
    moved[r] = coreDistance(w) / d0;
    std::printf(
        "[ measured ] rho_s/rho_f = %.1f beside a ring's core: distance to the core %.4f -> %.4f m (x "
        "%.3f)\n",
        ratios[r], d0, coreDistance(w), moved[r]);
  }
  EXPECT_LT(moved[0], 0.8 * moved[1]);  // drawn in
  EXPECT_GT(moved[2], 1.2 * moved[1]);  // flung out
}

// With bodies.drag = sphere a sphere released from rest in still water approaches its terminal velocity as
// the closed form of (m + M_a) dV/dt = (m - rho V) g - rho C_D A V^2 / 2 with Newton's C_D = 0.44 (the
// Reynolds number passes 1000 within the first millimetre a second): V = V_t tanh(g' t / V_t),
// g' = (rho_s - rho_f) g / (rho_s + rho_f / 2), V_t^2 = 2 (m - rho V) g / (rho C_D A).
TEST(BodyDynamics, SphereReleasedInWaterReachesTheDragCurvesTerminalVelocity) {
  for (double ratio : {2.0, 0.5}) {
    const std::string text =
        R"({"version": 1, "name": "terminal", "parameters": {"fluid.gravity": [0, -9.81, 0],
        "fluid.ambient_density": 1000, "time.dt": 0.005, "walls.panel_spacing": 0.02,
        "bodies.drag": "sphere", "bodies.drag_viscosity": 1e-6},
        "bodies": [{"type": "sphere", "radius": 0.1, "motion": "dynamic", "density": )" +
        std::to_string(1000.0 * ratio) + R"(}], "emitters": []})";
    World w;
    w.load(parseScene(text, "terminal.json"));
    const double r = 0.1, volume = 4.0 / 3.0 * kPi * r * r * r, area = kPi * r * r;
    const double weight = (ratio - 1.0) * 1000.0 * volume * 9.81;  // net downward force at rest (N)
    const double terminal = std::sqrt(2.0 * std::abs(weight) / (1000.0 * 0.44 * area));
    const double accel = std::abs(weight) / ((ratio + 0.5) * 1000.0 * volume);
    double worst = 0.0;
    while (w.stats().time < 1.5 - 1e-9) {
      w.step();
      const double t = w.stats().time, v = std::abs(double(w.bodies().bodies()[0].velocity.y));
      const double exact = terminal * std::tanh(accel * t / terminal);
      worst = std::max(worst, std::abs(v - exact) / terminal);
    }
    const double v = std::abs(double(w.bodies().bodies()[0].velocity.y));
    std::printf(
        "[ measured ] rho_s/rho_f = %.1f, R = 0.1 m in water: speed %.4f m/s after %.2f s, terminal %.4f; "
        "largest error against V_t tanh(g' t / V_t) %.2f%% of V_t\n",
        ratio, v, w.stats().time, terminal, 100.0 * worst);
    EXPECT_LT(worst, 0.01);
  }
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

// Dynamics in vacuum (no added mass, no buoyancy, no density field), under gravity unless `gravity` is off.
BodyMotionSettings vacuum(bool gravity = true) {
  BodyMotionSettings s;
  if (!gravity) s.gravity = glm::vec3(0.0f);
  s.ambientDensity = 0.0;
  return s;
}

// The dropped box of the contact tests: 0.3 x 0.1 x 0.2 m, 500 kg/m^3, tilted 25 degrees about z, released
// with its centre at height y.
nlohmann::json tiltedBox(double y) {
  return {{"type", "box"},
          {"half_extents", {0.15, 0.05, 0.1}},
          {"position", {0.0, y, 0.0}},
          {"rotation", {0.0, 0.0, 25.0}},
          {"motion", "dynamic"},
          {"density", 500.0},
          {"restitution", 0.3}};
}

// The height of a box body's lowest corner (m).
float lowestCorner(const Body& b) {
  float lowest = INFINITY;
  for (int c = 0; c < 8; ++c) {
    const glm::vec3 corner = b.geometry.size * glm::vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
    lowest = std::min(lowest, b.toWorld(corner).y);
  }
  return lowest;
}

// Degrees between a body's own y axis and the vertical.
float tiltOf(const Body& b) {
  return std::acos(std::min(1.0f, std::abs(glm::mat3_cast(b.orientation)[1].y))) * 57.29578f;
}

// A free body (no gravity, no fluid) turns by Euler's equations: its angular momentum is exact, its kinetic
// energy of rotation conserved to the time stepping, and a box spun about its intermediate axis, with a small
// perturbation, flips over and back (the tennis-racket instability: the component about that axis changes
// sign), while spins about the largest and smallest axes stay put.
TEST(BodyDynamics, FreeBodyKeepsItsAngularMomentumAndFlipsAboutItsIntermediateAxis) {
  for (const int axis : {0, 1, 2}) {
    // A perturbation across the spin axis. About y it must not lie along the linearized motion's stable
    // direction (x = z here, where it would decay to round-off and the flip would hang on rounding).
    glm::vec3 spin(0.05f, 0.03f, 0.0f);
    spin[axis] = 6.0f;  // rad/s; half extents x 0.05 < y 0.1 < z 0.2, so y is the intermediate axis
    BodySystem system;
    system.load(
        oneBody(
            {{"type", "box"}, {"half_extents", {0.2, 0.1, 0.05}}, {"motion", "dynamic"}, {"density", 800.0}}),
        0.06f);
    Body& b = system.bodies()[0];
    b.angularVelocity = spin;
    const BodyMotionSettings s = vacuum(false);
    const UniformGrid<float> none;
    const glm::vec3 L0 = system.inertia(0) * b.angularVelocity;
    const double E0 = 0.5 * glm::dot(b.angularVelocity, L0);
    double worstL = 0.0, worstE = 0.0;
    bool flipped = false;
    const glm::vec3 a0 = glm::mat3_cast(b.orientation)[axis];
    for (int n = 0; n < 5000; ++n) {
      system.advance(0.001, s, none);
      const glm::vec3 L = system.inertia(0) * b.angularVelocity;
      worstL = std::max(worstL, double(glm::length(L - L0) / glm::length(L0)));
      worstE = std::max(worstE, std::abs(0.5 * glm::dot(b.angularVelocity, L) - E0) / E0);
      // The body's own axis against its start: a flip turns it over.
      flipped = flipped || glm::dot(glm::mat3_cast(b.orientation)[axis], a0) < 0.0f;
    }
    std::printf("free box spun about body axis %d: |dL|/|L0| %.2e, |dE|/E0 %.2e over 5 s, %s\n", axis, worstL,
                worstE, flipped ? "flipped over" : "kept its axis");
    EXPECT_LT(worstL, 3e-5);  // measured 8e-6: the float spin's rounding over 5000 steps
    EXPECT_LT(worstE, 1e-4);  // measured 1.6e-5 (the midpoint rule's turn)
    // Axes: 0 is the box's longest (x, smallest inertia), 2 its shortest (largest inertia).
    EXPECT_EQ(flipped, axis == 1) << axis;
    EXPECT_NEAR(glm::length(b.position), 0.0f, 1e-6f);  // it turns about its centroid
  }
}

// A box released tilted over the ground plane, in vacuum: it lands on its lowest edge, the contact impulse
// turns it, and it comes to rest flat on a face at the height of its half extent, never below the plane and
// never gaining energy.
TEST(BodyDynamics, TiltedBoxDroppedOnTheGroundComesToRestFlat) {
  BodySystem system;
  system.load(
      readBodies(nlohmann::json::array(
                     {{{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 1, 0}}}, tiltedBox(0.3)}),
                 "test.json"),
      0.04f);
  const BodyMotionSettings s = vacuum();
  const UniformGrid<float> none;
  const Body& b = system.bodies()[0];
  const float m = float(b.mass());
  auto energy = [&] {
    const glm::vec3 w = b.angularVelocity;
    return 0.5 * m * glm::dot(b.velocity, b.velocity) + 0.5 * glm::dot(w, system.inertia(0) * w) +
           m * 9.81 * b.position.y;
  };
  const double e0 = energy();
  double gained = 0.0, previous = e0;
  float lowest = 1.0f;
  for (int n = 0; n < 4000; ++n) {
    system.advance(0.001, s, none);
    const double e = energy();
    gained = std::max(gained, e - previous);
    previous = e;
    lowest = std::min(lowest, lowestCorner(b));
  }
  // Flat: one of the box's axes is vertical; the one that is must be its shortest (y, half extent 0.05).
  const float tilt = tiltOf(b);
  std::printf(
      "tilted box after 4 s: height %.5f m (half extent 0.05), tilt %.3f deg, speed %.2e m/s, spin %.2e "
      "rad/s, lowest corner %.2e m, largest energy gain in a step %.2e J (of %.3f J)\n",
      b.position.y, tilt, glm::length(b.velocity), glm::length(b.angularVelocity), lowest, gained, e0);
  EXPECT_LT(tilt, 0.1f);
  EXPECT_NEAR(b.position.y, 0.05f, 1e-4f);
  EXPECT_LT(glm::length(b.velocity), 0.02f);
  EXPECT_LT(glm::length(b.angularVelocity), 0.2f);
  EXPECT_GT(lowest, -1e-4f);
  EXPECT_LT(gained, 1e-4 * e0);
}

// A box sliding on the ground in vacuum: Coulomb friction decelerates it at mu g, so it stops after
// v^2 / (2 mu g) in v / (mu g), without leaving the ground or tipping over.
TEST(BodyDynamics, BoxSlidingOnTheGroundStopsWhereCoulombFrictionSays) {
  const double v0 = 2.0, mu = 0.4, g = 9.81;
  BodySystem system;
  system.load(
      readBodies(nlohmann::json::array({{{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 1, 0}}},
                                        {{"type", "box"},
                                         {"half_extents", {0.1, 0.05, 0.1}},
                                         {"position", {0.0, 0.05, 0.0}},
                                         {"motion", "dynamic"},
                                         {"density", 500.0},
                                         {"velocity", {v0, 0.0, 0.0}},
                                         {"friction", mu}}}),
                 "test.json"),
      0.04f);
  const BodyMotionSettings s = vacuum();
  const UniformGrid<float> none;
  const Body& b = system.bodies()[0];
  const double dt = 0.001;
  double stopped = -1.0, highest = 0.0;
  for (int n = 1; n <= 1000; ++n) {
    system.advance(dt, s, none);
    highest = std::max(highest, double(b.position.y) - 0.05);
    if (stopped < 0.0 && std::abs(b.velocity.x) < 1e-3) stopped = n * dt;
  }
  const double distance = b.position.x, expected = v0 * v0 / (2.0 * mu * g), time = v0 / (mu * g);
  std::printf(
      "sliding box, mu %.1f: stopped after %.4f m in %.3f s (Coulomb: %.4f m in %.3f s), rose %.1e m, "
      "tilt %.2e\n",
      mu, distance, stopped, expected, time, highest, double(1.0f - glm::mat3_cast(b.orientation)[1].y));
  EXPECT_NEAR(distance, expected, 0.02 * expected);
  EXPECT_NEAR(stopped, time, 0.02 * time);
  EXPECT_LT(highest, 1e-3);
  EXPECT_LT(glm::length(b.velocity), 1e-3f);
}

// The same against another body: a box dropped tilted onto a static box (a table top 0.2 m high, in vacuum,
// no plane) lands on an edge, turns, and rests flat on the top at its half extent above it.
TEST(BodyDynamics, TiltedBoxDroppedOnAStaticBoxComesToRestFlatOnIt) {
  BodySystem system;
  system.load(readBodies(nlohmann::json::array({{{"type", "box"},
                                                 {"name", "table"},
                                                 {"half_extents", {0.5, 0.1, 0.5}},
                                                 {"position", {0.0, 0.1, 0.0}}},
                                                tiltedBox(0.45)}),
                         "test.json"),
              0.04f);
  const BodyMotionSettings s = vacuum();
  const UniformGrid<float> none;
  const Body& b = system.bodies()[1];
  float lowest = 1.0f;
  for (int n = 0; n < 4000; ++n) {
    system.advance(0.001, s, none);
    lowest = std::min(lowest, lowestCorner(b));
  }
  const float tilt = tiltOf(b);
  std::printf(
      "box on a table after 4 s: height %.5f m (resting 0.25), tilt %.3f deg, speed %.2e m/s, spin "
      "%.2e rad/s, lowest corner %.4f m (table top 0.2)\n",
      b.position.y, tilt, glm::length(b.velocity), glm::length(b.angularVelocity), lowest);
  EXPECT_LT(tilt, 1.0f);
  EXPECT_NEAR(b.position.y, 0.25f, 3e-3f);  // the collocation points stand for the surface: within a few mm
  EXPECT_LT(glm::length(b.velocity), 0.02f);
  EXPECT_LT(glm::length(b.angularVelocity), 0.1f);
  // Against a body the collocation points (0.04 m apart) stand for the surface: at the impact a corner
  // between them dips into the table by a few millimetres (measured 4.9 mm).
  EXPECT_GT(lowest, 0.2f - 1e-2f);
}

}  // namespace
}  // namespace eddy

namespace eddy {
namespace {

SceneBodies keyframed(const std::string& keys) {
  return readBodies(
      nlohmann::json::parse(R"([{"type": "box", "half_extents": [0.1, 0.1, 0.1], "motion": "kinematic",
      "keyframes": )" + keys +
                            "}]"),
      "keys.json");
}

// A keyframed body follows its path: positions linear in time between the keys, orientations by slerp, the
// fluid seeing each segment's velocity and spin, the last pose held.
TEST(BodyKeyframes, PoseVelocityAndSpinFollowThePath) {
  const std::string keys = R"([{"time": 0, "position": [0, 0, 0]},
      {"time": 1, "position": [1, 0, 0], "rotation": [0, 90, 0]},
      {"time": 3, "position": [1, 1, 0], "rotation": [0, 90, 0]}])";
  BodySystem system;
  system.load(keyframed(keys), 0.05f);
  const BodyMotionSettings motion;
  const UniformGrid<float> none;
  const float pi = 3.14159265f;
  struct Case {
    double t;
    glm::vec3 position, velocity, spin;
    float turn;  // degrees about y
  };
  for (const Case& c : {Case{0.25, {0.25f, 0, 0}, {1, 0, 0}, {0, pi / 2, 0}, 22.5f},
                        Case{0.5, {0.5f, 0, 0}, {1, 0, 0}, {0, pi / 2, 0}, 45.0f},
                        Case{2.0, {1, 0.5f, 0}, {0, 0.5f, 0}, {0, 0, 0}, 90.0f},
                        Case{5.0, {1, 1, 0}, {0, 0, 0}, {0, 0, 0}, 90.0f}}) {
    system.advance(0.01, motion, none, c.t);
    const Body& b = system.bodies()[0];
    EXPECT_LT(glm::length(b.position - c.position), 1e-5f) << c.t;
    EXPECT_LT(glm::length(b.velocity - c.velocity), 1e-5f) << c.t;
    EXPECT_LT(glm::length(b.angularVelocity - c.spin), 1e-4f) << c.t;
    const glm::quat expected = glm::angleAxis(glm::radians(c.turn), glm::vec3(0, 1, 0));
    EXPECT_GT(std::abs(glm::dot(b.orientation, expected)), 1.0f - 1e-6f) << c.t;
  }
}

// In a World the walls stage moves the body to its pose at the step's end, and the fluid is pushed out of it.
TEST(BodyKeyframes, AWorldMovesTheBodyAlongItsPath) {
  World w;
  w.load(parseScene(R"({"version": 1, "name": "keys", "parameters": {"time.dt": 0.02, "grid.spacing": 0.03,
      "walls.panel_spacing": 0.05},
    "bodies": [{"type": "sphere", "radius": 0.1, "motion": "kinematic",
                "keyframes": [{"time": 0, "position": [-0.5, 0, 0]}, {"time": 1, "position": [0.5, 0, 0]}]}],
    "emitters": [{"type": "density_ball", "center": [0, 0, 0], "radius": 0.15, "density_excess": 10,
                  "spacing": 0.03}]})",
                    "keys.json"));
  for (int n = 0; n < 25; ++n) w.step();
  const Body& b = w.bodies().bodies()[0];
  const double t = w.stats().time;
  EXPECT_NEAR(b.position.x, -0.5 + t, 1e-5) << t;
  EXPECT_NEAR(b.velocity.x, 1.0, 1e-5);
  for (const glm::vec3& x : w.vortons().position) EXPECT_GE(b.distance(x), 0.0f);
}

TEST(BodyKeyframes, BadKeyframesNameTheField) {
  auto message = [](const std::string& body) {
    try {
      readBodies(nlohmann::json::parse("[" + body + "]"), "keys.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string box = R"({"type": "box", "half_extents": [0.1, 0.1, 0.1], "motion": "kinematic", )";
  const std::string late = message(box + R"("keyframes": [{"time": 1, "position": [0, 0, 0]},
      {"time": 1, "position": [1, 0, 0]}]})");
  EXPECT_NE(late.find("bodies[0].keyframes[1].time"), std::string::npos) << late;
  const std::string one = message(box + R"("keyframes": [{"time": 0, "position": [0, 0, 0]}]})");
  EXPECT_NE(one.find("bodies[0].keyframes"), std::string::npos) << one;
  const std::string both =
      message(box + R"("velocity": [1, 0, 0], "keyframes": [{"time": 0, "position": [0, 0, 0]},
      {"time": 1, "position": [1, 0, 0]}]})");
  EXPECT_NE(both.find("replaces velocity"), std::string::npos) << both;
  const std::string missing =
      message(box + R"("keyframes": [{"time": 0}, {"time": 1, "position": [1, 0, 0]}]})");
  EXPECT_NE(missing.find("bodies[0].keyframes[0].position"), std::string::npos) << missing;
}

}  // namespace
}  // namespace eddy
