// A plane wall by the method of images: the mirror's algebra, no flow through the plane for any solver, and
// bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"
#include "sim/bodies/walls.h"
#include "sim/velocity/velocity_solver.h"
#include "sim/world.h"

namespace eddy {
namespace {

Plane tiltedPlane() {
  Plane p;
  p.point = glm::vec3(0.1f, -0.2f, 0.05f);
  p.normal = glm::normalize(glm::vec3(0.3f, 1.0f, -0.2f));
  return p;
}

TEST(Walls, MirrorIsAnInvolutionAndReflectsVorticityAsAPseudovector) {
  const Plane p = tiltedPlane();
  const glm::vec3 x(0.7f, 0.4f, -0.3f), w(1.0f, -2.0f, 0.5f);
  EXPECT_NEAR(p.distance(p.mirror(x)), -p.distance(x), 1e-6f);
  EXPECT_LT(glm::length(p.mirror(p.mirror(x)) - x), 1e-6f);
  const glm::vec3 wi = p.mirrorVorticity(w);
  EXPECT_NEAR(glm::dot(wi, p.normal), glm::dot(w, p.normal), 1e-6f);  // the normal part is kept
  const glm::vec3 t = w - glm::dot(w, p.normal) * p.normal, ti = wi - glm::dot(wi, p.normal) * p.normal;
  EXPECT_LT(glm::length(ti + t), 1e-6f);  // the tangential part flips
}

// u . n on the plane vanishes for the vortons and their images, whatever the vortons (each image pair's
// normal velocities cancel there); the tangential slip does not.
TEST(Walls, NoFlowThroughThePlaneForEverySolver) {
  const Plane p = tiltedPlane();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  Vortons v;
  while (v.size() < 3000) {
    const glm::vec3 x(u(rng), u(rng) + 0.3f, u(rng));
    if (p.distance(x) < 0.05f) continue;
    v.add(x, glm::vec3(u(rng), u(rng), u(rng)) * 20.0f, 0.04f, 6.4e-5f);
  }
  Vortons both;
  withImages(v, p, both);
  ASSERT_EQ(both.size(), 2 * v.size());
  // Points on the plane.
  glm::vec3 e1 = glm::normalize(glm::cross(p.normal, glm::vec3(0, 0, 1))), e2 = glm::cross(p.normal, e1);
  std::vector<glm::vec3> on;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) on.push_back(p.point + 0.05f * (float(i) * e1 + float(j) * e2));
  for (const std::string name : {"direct", "treecode", "poisson"}) {
    auto solver = makeVelocitySolver(name);
    VelocityOptions o;
    o.theta = 0.4f;
    solver->configure(o);
    std::vector<glm::vec3> vel(on.size());
    solver->computeVelocity(both, on, vel);
    double normal = 0.0, tangential = 0.0;
    for (const glm::vec3& w : vel) {
      normal = std::max(normal, double(std::abs(glm::dot(w, p.normal))));
      tangential = std::max(tangential, double(glm::length(w - glm::dot(w, p.normal) * p.normal)));
    }
    std::printf("%s: max |u.n| %.3g, max |u_t| %.3g on the plane\n", name.c_str(), normal, tangential);
    EXPECT_GT(tangential, 0.01);
    EXPECT_LT(normal, (name == "direct" ? 1e-5 : 2e-3) * tangential) << name;
  }
}

TEST(Walls, BadBodiesNameTheirField) {
  auto load = [](const std::string& bodies) {
    World w;
    w.load(parseScene(R"({"version": 1, "name": "x", "bodies": )" + bodies + "}", "walls.json"));
  };
  const std::pair<const char*, const char*> cases[] = {
      {R"([{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 0]}])", "bodies[0].normal"},
      {R"([{"type": "cone", "point": [0, 0, 0], "normal": [0, 1, 0]}])", "bodies[0].type"},
      {R"([{"type": "sphere", "position": [0, 0, 0]}])", "bodies[0].radius"},
      {R"([{"type": "plane", "point": [0, 0, 0]}])", "bodies[0].normal"},
      {R"([{"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "colour": 1}])", "bodies[0]"},
      {R"([{"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0]},
           {"type": "plane", "point": [0, 1, 0], "normal": [0, -1, 0]}])",
       "bodies[1]"},
      {R"({"type": "plane"})", "bodies"}};
  for (const auto& [text, field] : cases) {
    try {
      load(text);
      FAIL() << "accepted " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("walls.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace eddy
