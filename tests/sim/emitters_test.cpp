#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "sim/emitters.h"

namespace eddy {
namespace {

TEST(Emitters, RingCirculationImpulseAndCount) {
  VortexRing ring;
  ring.center = glm::vec3(1.0f, 2.0f, 3.0f);
  ring.axis = glm::vec3(0, 1, 0);
  ring.ringRadius = 0.5f;
  ring.coreRadius = 0.05f;
  ring.circulation = 1.5f;
  ring.vortons = 3000;
  Vortons v;
  emit(ring, v);
  EXPECT_NEAR(double(v.size()), 3000.0, 600.0);
  // Linear impulse of a ring: 1/2 sum x x omega V = Gamma pi R^2 axis (to O(a^2/R^2)), independent of origin.
  glm::dvec3 impulse(0.0), total(0.0);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const glm::dvec3 w = glm::dvec3(v.vorticity[i]) * double(v.volume[i]);
    impulse += 0.5 * glm::cross(glm::dvec3(v.position[i]), w);
    total += w;
  }
  const double expected = ring.circulation * std::numbers::pi * ring.ringRadius * ring.ringRadius;
  EXPECT_NEAR(impulse.y, expected, 0.02 * expected);
  EXPECT_NEAR(impulse.x, 0.0, 1e-3 * expected);
  EXPECT_LT(glm::length(total), 1e-4 * expected);  // a closed ring carries no net vorticity
}

TEST(Emitters, DensityBallVolumeAndMass) {
  DensityBall b;
  b.radius = 0.3f;
  b.spacing = 0.03f;
  b.densityExcess = 2.0f;
  Vortons v;
  emit(b, v);
  double volume = 0.0;
  for (float x : v.volume) volume += x;
  const double exact = 4.0 / 3.0 * std::numbers::pi * 0.027;
  EXPECT_NEAR(volume, exact, 0.01 * exact);  // the boundary cells carry their inside fraction
  for (const auto& w : v.vorticity) EXPECT_EQ(w, glm::vec3(0.0f));
}

TEST(Emitters, SceneErrorsNameTheEmitterField) {
  Vortons v;
  auto err = [&](const char* text) {
    try {
      emitScene(nlohmann::json::parse(text), "s.json", v);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(
      err(R"([{"type": "density_ball", "center": [0,0,0], "radius": -1, "density_excess": 1, "spacing": 0.1}])")
          .find("emitters[0].radius"),
      std::string::npos);
  EXPECT_NE(err(R"([{"type": "teapot"}])").find("emitters[0].type"), std::string::npos);
  EXPECT_NE(err(R"([{"type": "vortex_ring", "center": [0,0,0], "ring_radius": 1, "core_radius": 0.1,
                     "circulation": 1, "colour": 3}])")
                .find("emitters[0].colour"),
            std::string::npos);
  EXPECT_NE(
      err(R"([{"type": "density_ball", "center": [0,0,0], "radius": 10, "density_excess": 1, "spacing": 0.001}])")
          .find("increase spacing"),
      std::string::npos);
}

}  // namespace
}  // namespace eddy
