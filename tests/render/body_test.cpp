// Solid bodies (FrameView::bodies) in the raymarch, against independent truth: the silhouette of a sphere
// body against its analytic projection; a rotated box, an open box and a bowl covering exactly the pixels
// whose rays meet them (slab tests of the boxes they are made of; a dense CPU march for the bowl); a body in
// front of the liquid hiding it, one behind it and one inside it seen through the refraction (the last at
// Snell's magnified radius); the umbra of a body on the ground and on another body at the ambient-only
// radiance; smoke in front of a body attenuated as Beer-Lambert says up to the body; the 16-body limit; the
// overlay's body arrows; frames without drawable bodies rendering exactly as before bodies existed; and mesh
// bodies (a distance lattice as a 3D texture) covering their analytic disc, with the four-lattice limit.
// Pixels are turned back into linear radiance by inverting the shader's tone map (ACES fit, gamma 2).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include "reference_scenes.h"
#include "render/camera_math.h"

namespace eddy {
namespace {

// The ray the raymarcher sends through image pixel (x, y), rows top first, pixel centres at +0.5.
glm::dvec3 imageRay(const Camera& c, int width, int height, int x, int y) {
  glm::vec3 f, r, up;
  cameraBasis(c, f, r, up);
  const double t = tanHalfFov(c), aspect = double(width) / double(height);
  const double nx = (x + 0.5) / width * 2.0 - 1.0, ny = (height - 1 - y + 0.5) / height * 2.0 - 1.0;
  return glm::normalize(glm::dvec3(f) + nx * t * aspect * glm::dvec3(r) + ny * t * glm::dvec3(up));
}
// Image pixel of a world point (inverse of imageRay, to the nearest pixel).
void project(const Camera& c, int width, int height, glm::vec3 p, int& x, int& y) {
  glm::vec3 f, r, u;
  cameraBasis(c, f, r, u);
  const glm::vec3 rel = p - c.eye;
  const float t = tanHalfFov(c), z = glm::dot(rel, f), aspect = float(width) / float(height);
  x = int(std::floor((glm::dot(rel, r) / (z * t * aspect) * 0.5 + 0.5) * width));
  y = height - 1 - int(std::floor((glm::dot(rel, u) / (z * t) * 0.5 + 0.5) * height));
}

// Linear radiance of an 8-bit channel: inverse of sqrt(ACES(c)) (raymarch.frag's toneMap, exposure 1).
double untone(std::uint8_t v) {
  const double y = (v / 255.0) * (v / 255.0);
  if (y <= 0.0) return 0.0;
  const double a = 2.43 * y - 2.51, b = 0.59 * y - 0.03, c = 0.14 * y;
  return (-b - std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
}
// Mean linear radiance of the 3x3 pixels around (x, y).
glm::dvec3 radiance(const Image& image, int x, int y) {
  glm::dvec3 sum(0.0);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const std::uint8_t* p = image.pixel(x + dx, y + dy);
      sum += glm::dvec3(untone(p[0]), untone(p[1]), untone(p[2]));
    }
  return sum / 9.0;
}

// Ray (o, d) against the box |p - centre| <= half (axis-aligned in the frame o and d are given in).
bool rayBox(glm::dvec3 o, glm::dvec3 d, glm::dvec3 centre, glm::dvec3 half, double& tNear) {
  double near = 0.0, far = 1e30;
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / (std::abs(d[a]) > 1e-15 ? d[a] : 1e-15);
    double t0 = (centre[a] - half[a] - o[a]) * inv, t1 = (centre[a] + half[a] - o[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    near = std::max(near, t0), far = std::min(far, t1);
  }
  tNear = near;
  return near <= far;
}
bool raySphere(glm::dvec3 o, glm::dvec3 d, glm::dvec3 centre, double r, double& tNear) {
  const glm::dvec3 oc = o - centre;
  const double b = glm::dot(oc, d), disc = b * b - (glm::dot(oc, oc) - r * r);
  if (disc < 0.0) return false;
  tNear = -b - std::sqrt(disc);
  return -b + std::sqrt(disc) > 0.0;
}

// A body's frame: local = conjugate(orientation) * (x - position).
struct Frame {
  glm::dquat toLocal;
  glm::dvec3 position;
  explicit Frame(const BodyView& b)
      : toLocal(glm::conjugate(glm::normalize(glm::dquat(b.orientation)))), position(b.position) {}
  glm::dvec3 point(glm::dvec3 x) const { return toLocal * (x - position); }
  glm::dvec3 direction(glm::dvec3 d) const { return toLocal * d; }
};

// Does the ray meet the body? Boxes by slab tests (an open box is its floor and four walls), a sphere by the
// quadratic; anything else by dense sampling of `inside` along the ray over [0, far] (1e-3 steps).
using Hit = std::function<bool(glm::dvec3 o, glm::dvec3 d)>;
Hit boxHit(const BodyView& b) {
  const Frame f(b);
  return [=](glm::dvec3 o, glm::dvec3 d) {
    double t;
    return rayBox(f.point(o), f.direction(d), glm::dvec3(0.0), glm::dvec3(b.size), t);
  };
}
Hit openBoxHit(const BodyView& b) {
  const Frame f(b);
  const glm::dvec3 e(b.size);
  const double t = b.thickness;
  // Floor: below the cavity, the full outer footprint; walls: around the cavity, its full height.
  const std::vector<std::pair<glm::dvec3, glm::dvec3>> boxes = {
      {{0.0, -e.y - 0.5 * t, 0.0}, {e.x + t, 0.5 * t, e.z + t}},
      {{e.x + 0.5 * t, 0.0, 0.0}, {0.5 * t, e.y, e.z + t}},
      {{-e.x - 0.5 * t, 0.0, 0.0}, {0.5 * t, e.y, e.z + t}},
      {{0.0, 0.0, e.z + 0.5 * t}, {e.x + t, e.y, 0.5 * t}},
      {{0.0, 0.0, -e.z - 0.5 * t}, {e.x + t, e.y, 0.5 * t}}};
  return [=](glm::dvec3 o, glm::dvec3 d) {
    const glm::dvec3 lo = f.point(o), ld = f.direction(d);
    double tn;
    for (const auto& [c, h] : boxes)
      if (rayBox(lo, ld, c, h, tn)) return true;
    return false;
  };
}
Hit sampledHit(const BodyView& b, std::function<bool(glm::dvec3 local)> inside, double radius) {
  const Frame f(b);
  return [=](glm::dvec3 o, glm::dvec3 d) {
    double t0;
    if (!raySphere(o, d, f.position, radius, t0)) return false;
    const glm::dvec3 lo = f.point(o), ld = f.direction(d);
    for (double t = std::max(t0, 0.0); t < t0 + 2.0 * radius; t += 1e-3)
      if (inside(lo + ld * t)) return true;
    return false;
  };
}

// Pixels that differ from `background` by more than `threshold` in some channel: where something was drawn.
std::vector<char> drawn(const Image& image, const Image& background, int threshold = 10) {
  std::vector<char> mask(std::size_t(image.width) * std::size_t(image.height));
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t *a = image.pixel(x, y), *b = background.pixel(x, y);
      int diff = 0;
      for (int c = 0; c < 3; ++c) diff = std::max(diff, std::abs(int(a[c]) - int(b[c])));
      mask[std::size_t(y) * std::size_t(image.width) + std::size_t(x)] = diff > threshold;
    }
  return mask;
}

std::vector<char> truthMask(const Camera& camera, int width, int height, const Hit& hit) {
  std::vector<char> mask(std::size_t(width) * std::size_t(height));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      mask[std::size_t(y) * std::size_t(width) + std::size_t(x)] =
          hit(glm::dvec3(camera.eye), imageRay(camera, width, height, x, y));
  return mask;
}

// Compares a rendered coverage with the truth: `interiorMismatches` counts pixels whose 3x3 neighbourhood
// the truth calls all hit or all miss (not on a silhouette) yet the picture disagrees; `edgeMismatches` the
// rest of the disagreements.
struct Agreement {
  long truthHits = 0, drawnHits = 0, interiorMismatches = 0, edgeMismatches = 0;
};
Agreement agreement(const std::vector<char>& truth, const std::vector<char>& mask, int width, int height) {
  Agreement a;
  auto at = [&](const std::vector<char>& m, int x, int y) {
    return m[std::size_t(y) * std::size_t(width) + std::size_t(x)] != 0;
  };
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const bool t = at(truth, x, y), m = at(mask, x, y);
      a.truthHits += t, a.drawnHits += m;
      if (t == m) continue;
      bool uniform = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = std::clamp(x + dx, 0, width - 1), v = std::clamp(y + dy, 0, height - 1);
          uniform &= at(truth, u, v) == t;
        }
      (uniform ? a.interiorMismatches : a.edgeMismatches) += 1;
    }
  return a;
}

BodyView body(BodyShape shape, glm::vec3 position, glm::vec3 size, float thickness = 0.0f,
              glm::quat orientation = glm::quat(1.0f, 0.0f, 0.0f, 0.0f)) {
  BodyView b;
  b.shape = shape;
  b.position = position;
  b.size = size;
  b.thickness = thickness;
  b.orientation = orientation;
  b.color = {0.9f, 0.1f, 0.1f};
  return b;
}

FrameView withBodies(const std::vector<BodyView>& bodies) {
  FrameView f;
  f.bodies = bodies;
  return f;
}

// Ambient light only (no sun, so no shadows to tell apart from the bodies), grey sky, flat grey ground far
// below: a drawn body is red on grey.
RenderSettings coverageSettings(int width, int height) {
  RenderSettings s;
  s.width = width, s.height = height;
  s.sunColor = glm::vec3(0.0f);
  s.skyZenith = s.skyHorizon = glm::vec3(0.5f);
  s.groundColorA = s.groundColorB = glm::vec3(0.2f);
  s.groundHeight = -5.0f;
  return s;
}

// On the z axis 3 m out, looking at the origin.
Camera axisCamera(float fovYDegrees) {
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = fovYDegrees;
  return camera;
}

class BodyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = OffscreenRenderer::create(240, 180).release(); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static void save(const std::string& name, const Image& image) {
    writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/body-" + name + ".png", image);
  }
  static OffscreenRenderer* renderer_;
};
OffscreenRenderer* BodyTest::renderer_ = nullptr;

// A sphere body on the camera axis covers the disc of radius f tan(asin(r / D)) pixels, and per pixel
// exactly the rays that meet it (off the silhouette's one-pixel rim).
TEST_F(BodyTest, SphereSilhouetteMatchesTheAnalyticProjection) {
  const int n = 200;
  const RenderSettings s = coverageSettings(n, n);
  const Camera camera = axisCamera(40.0f);
  const double r = 0.5, distance = 3.0;
  const Image background = renderer_->render(FrameView{}, camera, s);
  const std::vector<BodyView> bodies = {body(BodyShape::Sphere, glm::vec3(0.0f), glm::vec3(float(r)))};
  const Image image = renderer_->render(withBodies(bodies), camera, s);
  save("sphere", image);
  const std::vector<char> mask = drawn(image, background);
  const std::vector<char> truth = truthMask(camera, n, n, [&](glm::dvec3 o, glm::dvec3 d) {
    double t;
    return raySphere(o, d, glm::dvec3(0.0), r, t);
  });
  const Agreement a = agreement(truth, mask, n, n);
  const double f = 0.5 * n / std::tan(0.5 * 40.0 * 3.14159265358979323846 / 180.0);
  const double radiusPx = f * std::tan(std::asin(r / distance));
  const double area = 3.14159265358979323846 * radiusPx * radiusPx;
  std::printf(
      "[ bodies ] sphere: %ld px drawn, analytic disc %.1f px (radius %.2f px), per-pixel truth %ld; "
      "mismatches %ld on the rim, %ld inside\n",
      a.drawnHits, area, radiusPx, a.truthHits, a.edgeMismatches, a.interiorMismatches);
  EXPECT_NEAR(double(a.drawnHits), area, 0.01 * area);
  EXPECT_EQ(a.interiorMismatches, 0);
  EXPECT_LE(a.edgeMismatches, long(0.1 * 2.0 * 3.14159265358979323846 * radiusPx));
}

// A rotated box, an open box (seen into from above), a tilted bowl, a capsule, a cylinder and a closed tank:
// drawn exactly where the truth says the rays meet them, off their one-pixel silhouettes.
TEST_F(BodyTest, EachShapeCoversTheRaysThatMeetIt) {
  const int w = 240, h = 180;
  const RenderSettings s = coverageSettings(w, h);
  Camera camera;
  camera.eye = {1.1f, 1.5f, 2.3f};
  camera.target = {0.0f, -0.05f, 0.0f};
  camera.fovYDegrees = 40.0f;
  const Image background = renderer_->render(FrameView{}, camera, s);
  const float t = 0.08f;
  const BodyView box = body(BodyShape::Box, {0.1f, 0.0f, -0.1f}, {0.35f, 0.2f, 0.25f}, 0.0f,
                            glm::angleAxis(0.7f, glm::normalize(glm::vec3(1.0f, 1.0f, 0.0f))));
  const BodyView open = body(BodyShape::OpenBox, {0.0f, 0.0f, 0.0f}, {0.4f, 0.25f, 0.3f}, t,
                             glm::angleAxis(0.5f, glm::vec3(0.0f, 1.0f, 0.0f)));
  const BodyView bowl = body(BodyShape::Bowl, {0.0f, 0.1f, 0.0f}, {0.45f, 0.0f, 0.0f}, 0.07f,
                             glm::angleAxis(0.35f, glm::vec3(1.0f, 0.0f, 0.0f)));
  const float bowlR = bowl.size.x, bowlT = bowl.thickness, m = bowlR + 0.5f * bowlT;
  // The bowl's solid: its hemispherical shell below y = 0 and the rounded rim (a torus) at y = 0.
  auto inBowl = [=](glm::dvec3 p) {
    const double rho = std::hypot(p.x, p.z), len = glm::length(p);
    if (p.y <= 0.0) return std::abs(len - m) <= 0.5 * bowlT;
    return std::hypot(rho - m, p.y) <= 0.5 * bowlT;
  };
  const BodyView capsule = body(BodyShape::Capsule, {0.0f, 0.0f, 0.0f}, {0.18f, 0.35f, 0.0f}, 0.0f,
                                glm::angleAxis(1.0f, glm::normalize(glm::vec3(0.0f, 0.3f, 1.0f))));
  auto inCapsule = [=](glm::dvec3 p) {
    p.y -= std::clamp(p.y, -double(capsule.size.y), double(capsule.size.y));
    return glm::length(p) <= capsule.size.x;
  };
  const BodyView cylinder = body(BodyShape::Cylinder, {0.05f, 0.0f, 0.0f}, {0.3f, 0.25f, 0.0f}, 0.0f,
                                 glm::angleAxis(0.6f, glm::vec3(0.0f, 0.0f, 1.0f)));
  auto inCylinder = [=](glm::dvec3 p) {
    return std::hypot(p.x, p.z) <= cylinder.size.x && std::abs(p.y) <= cylinder.size.y;
  };
  // A closed tank seen from outside is its outer box.
  BodyView tank = body(BodyShape::Tank, {0.0f, 0.0f, 0.0f}, {0.3f, 0.2f, 0.25f}, 0.05f,
                       glm::angleAxis(-0.4f, glm::vec3(0.0f, 1.0f, 0.0f)));
  BodyView tankOuter = tank;
  tankOuter.size += tank.thickness;
  const struct {
    const char* name;
    BodyView b;
    Hit hit;
  } cases[] = {{"box", box, boxHit(box)},
               {"open-box", open, openBoxHit(open)},
               {"bowl", bowl, sampledHit(bowl, inBowl, bowlR + bowlT)},
               {"capsule", capsule, sampledHit(capsule, inCapsule, capsule.size.x + capsule.size.y)},
               {"cylinder", cylinder, sampledHit(cylinder, inCylinder, std::hypot(0.3f, 0.25f))},
               {"tank", tank, boxHit(tankOuter)}};
  for (const auto& c : cases) {
    const std::vector<BodyView> bodies = {c.b};
    const Image image = renderer_->render(withBodies(bodies), camera, s);
    save(c.name, image);
    const Agreement a = agreement(truthMask(camera, w, h, c.hit), drawn(image, background), w, h);
    std::printf("[ bodies ] %s: %ld px drawn, truth %ld; mismatches %ld on silhouettes, %ld elsewhere\n",
                c.name, a.drawnHits, a.truthHits, a.edgeMismatches, a.interiorMismatches);
    EXPECT_GT(a.truthHits, 1500) << c.name;
    EXPECT_EQ(a.interiorMismatches, 0) << c.name;
    EXPECT_LE(a.edgeMismatches, a.truthHits / 50) << c.name;
  }
}

// A liquid ball (sampled SDF) and bodies in front of it, behind it and inside it.
struct LiquidScene {
  UniformGrid<float> sdf = reference::sampleSdf(64, [](glm::vec3 p) { return glm::length(p) - 0.4f; });
  FrameView frame(const std::vector<BodyView>& bodies) const {
    FrameView f;
    f.sdf = &sdf;
    f.hasSurface = true;
    f.bodies = bodies;
    return f;
  }
};

// Where a body in front of the liquid projects, the picture is the body's alone (the liquid stops at it);
// around it the liquid is still drawn.
TEST_F(BodyTest, ABodyInFrontOccludesTheLiquid) {
  const int w = 240, h = 180;
  RenderSettings s;
  s.width = w, s.height = h;
  Camera camera;
  camera.eye = {0.0f, 0.2f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 40.0f;
  const LiquidScene liquid;
  const std::vector<BodyView> bodies = {body(BodyShape::Box, {0.12f, 0.05f, 0.75f}, {0.15f, 0.12f, 0.05f},
                                             0.0f, glm::angleAxis(0.3f, glm::vec3(0.0f, 0.0f, 1.0f)))};
  const Image both = renderer_->render(liquid.frame(bodies), camera, s);
  save("occludes-liquid", both);
  const Image bodyOnly = renderer_->render(withBodies(bodies), camera, s);
  const Image liquidOnly = renderer_->render(liquid.frame({}), camera, s);
  const std::vector<char> bodyTruth = truthMask(camera, w, h, boxHit(bodies[0]));
  const std::vector<char> liquidTruth = truthMask(camera, w, h, [](glm::dvec3 o, glm::dvec3 d) {
    double t;
    return raySphere(o, d, glm::dvec3(0.0), 0.4, t);
  });
  long overlap = 0, overlapDiffering = 0, liquidOnlyPx = 0, liquidShown = 0;
  int worst = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      // Only pixels well inside both masks or well outside the body's.
      bool inBody = true, outBody = true, inLiquid = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::size_t i = std::size_t(y + dy) * std::size_t(w) + std::size_t(x + dx);
          inBody &= bodyTruth[i] != 0, outBody &= bodyTruth[i] == 0, inLiquid &= liquidTruth[i] != 0;
        }
      if (inBody && inLiquid) {
        ++overlap;
        int diff = 0;
        for (int c = 0; c < 3; ++c)
          diff = std::max(diff, std::abs(int(both.pixel(x, y)[c]) - int(bodyOnly.pixel(x, y)[c])));
        worst = std::max(worst, diff);
        overlapDiffering += diff > 2;
      } else if (outBody && inLiquid) {
        ++liquidOnlyPx;
        liquidShown += std::memcmp(both.pixel(x, y), liquidOnly.pixel(x, y), 3) == 0;
      }
    }
  std::printf(
      "[ bodies ] occlusion: %ld px of the body over the liquid, worst channel difference from the body "
      "alone %d, %ld differ by > 2; %ld of %ld liquid px beside it as without the body\n",
      overlap, worst, overlapDiffering, liquidShown, liquidOnlyPx);
  EXPECT_GT(overlap, 500);
  EXPECT_EQ(overlapDiffering, 0);
  EXPECT_GT(liquidOnlyPx, 1500);
  EXPECT_GE(liquidShown, liquidOnlyPx * 95 / 100);  // the rest: reflections or refractions that meet the body
}

// Through the refracting liquid: a red wall behind the ball shows in it; a red sphere at the ball's centre
// shows at Snell's magnified size. A ray of impact parameter b enters a ball of radius R and index n with
// impact parameter b / n about the centre (R sin(theta_t) = R sin(theta_i) / n), so it meets a concentric
// sphere of radius r when b < n r: the inner sphere looks n times its radius, f tan(asin(n r / D)) pixels.
TEST_F(BodyTest, BodiesAreSeenThroughTheRefractingLiquid) {
  const int n = 200;
  RenderSettings s;
  s.width = s.height = n;
  s.absorption = 0.0f;
  s.groundHeight = -10.0f;
  s.groundColorA = s.groundColorB = glm::vec3(0.3f);
  s.skyZenith = s.skyHorizon = glm::vec3(0.2f, 0.3f, 0.6f);
  Camera camera;
  camera.eye = {0.0f, 0.0f, 4.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 30.0f;
  const LiquidScene liquid;
  auto redness = [](const Image& image, int x, int y) {
    const glm::dvec3 c = radiance(image, x, y);
    return c.r / std::max(c.g, 1e-6);
  };
  const Image plain = renderer_->render(liquid.frame({}), camera, s);
  BodyView wall = body(BodyShape::Box, {0.0f, 0.0f, -1.6f}, {2.0f, 2.0f, 0.1f});
  wall.color = {1.0f, 0.0f, 0.0f};
  const Image behind = renderer_->render(liquid.frame({wall}), camera, s);
  save("behind-liquid", behind);
  const double plainRed = redness(plain, n / 2, n / 2), behindRed = redness(behind, n / 2, n / 2);
  std::printf("[ bodies ] red/green at the ball's centre: %.3f without the wall, %.3f with it\n", plainRed,
              behindRed);
  EXPECT_GT(behindRed, 5.0 * plainRed);

  const float r = 0.15f, ior = s.refractiveIndex, distance = 4.0f;
  BodyView core = body(BodyShape::Sphere, glm::vec3(0.0f), glm::vec3(r));
  core.color = {1.0f, 0.0f, 0.0f};
  const Image inside = renderer_->render(liquid.frame({core}), camera, s);
  save("inside-liquid", inside);
  // The red pixels: those where red dominates (sky, ground and the clear liquid are neutral or blue).
  long red = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const std::uint8_t* p = inside.pixel(x, y);
      red += p[0] > p[1] + 12 && p[0] > p[2] + 12;
    }
  const double f = 0.5 * n / std::tan(0.5 * 30.0 * 3.14159265358979323846 / 180.0);
  const double apparent = f * std::tan(std::asin(ior * r / distance));
  const double area = 3.14159265358979323846 * apparent * apparent;
  std::printf(
      "[ bodies ] sphere inside the liquid: %ld red px, Snell's magnified disc %.1f px (radius %.2f px, "
      "unmagnified %.1f px)\n",
      red, area, apparent, area / (ior * ior));
  EXPECT_NEAR(double(red), area, 0.05 * area);
}

// The umbra of a sphere on the ground has the ambient-only radiance and a sunlit ground pixel the sun's
// Lambert term on top (both through the aerial perspective): L = base (E_sun cos / pi [lit] + ambient) a +
// horizon (1 - a), a = exp(-0.015 t). And a sphere over a box shadows the box's top face the same way.
TEST_F(BodyTest, ShadowsDarkenTheGroundAndOtherBodies) {
  const int w = 240, h = 180;
  RenderSettings s;
  s.width = w, s.height = h;
  s.groundHeight = 0.0f;
  s.groundColorA = s.groundColorB = glm::vec3(0.4f);
  s.sunDirection = glm::vec3(0.3f, 1.0f, 0.2f);
  Camera camera;
  camera.eye = {0.0f, 2.5f, 3.5f};
  camera.target = {0.0f, 0.3f, 0.0f};
  camera.fovYDegrees = 45.0f;
  const glm::dvec3 sun = glm::normalize(glm::dvec3(s.sunDirection));
  const glm::dvec3 ambient = 0.5 * glm::dvec3(s.skyHorizon + s.skyZenith) * 0.6;
  const glm::dvec3 sunLight = glm::dvec3(s.sunColor) * sun.y / 3.14159265358979323846;
  auto expected = [&](glm::dvec3 base, glm::dvec3 light, glm::dvec3 at) {
    const double a = std::exp(-0.015 * glm::length(at - glm::dvec3(camera.eye)));
    return base * light * a + glm::dvec3(s.skyHorizon) * (1.0 - a);
  };
  auto check = [&](const Image& image, const char* what, glm::dvec3 base, glm::dvec3 umbra, glm::dvec3 lit) {
    int x, y;
    project(camera, w, h, glm::vec3(umbra), x, y);
    const glm::dvec3 dark = radiance(image, x, y), wantDark = expected(base, ambient, umbra);
    project(camera, w, h, glm::vec3(lit), x, y);
    const glm::dvec3 bright = radiance(image, x, y), wantBright = expected(base, sunLight + ambient, lit);
    std::printf(
        "[ bodies ] %s: umbra %.4f %.4f %.4f (ambient only: %.4f %.4f %.4f), sunlit %.4f %.4f %.4f "
        "(%.4f %.4f %.4f)\n",
        what, dark.r, dark.g, dark.b, wantDark.r, wantDark.g, wantDark.b, bright.r, bright.g, bright.b,
        wantBright.r, wantBright.g, wantBright.b);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(dark[c], wantDark[c], 0.05 * wantDark[c]) << what << " channel " << c;
      // Bodies add a faint highlight to the Lambert term: at least it, at most 10% more.
      EXPECT_GE(bright[c], 0.96 * wantBright[c]) << what << " channel " << c;
      EXPECT_LE(bright[c], 1.10 * wantBright[c]) << what << " channel " << c;
      EXPECT_LT(dark[c], 0.6 * bright[c]) << what << " channel " << c;
    }
  };
  // On the ground: the centre of the umbra is where the sun's ray through the sphere's centre lands.
  const glm::dvec3 centre(0.0, 0.8, 0.0);
  const std::vector<BodyView> ball = {body(BodyShape::Sphere, glm::vec3(centre), glm::vec3(0.3f))};
  const Image ground = renderer_->render(withBodies(ball), camera, s);
  save("shadow-ground", ground);
  check(ground, "ground", glm::dvec3(0.4), centre - sun * (centre.y / sun.y), glm::dvec3(0.9, 0.0, 0.7));

  // On a body: a slab whose top face (y = 0.55) lies under a smaller sphere.
  const glm::dvec3 above(0.0, 1.2, 0.0);
  std::vector<BodyView> stack = {body(BodyShape::Box, {0.0f, 0.5f, 0.0f}, {1.0f, 0.05f, 1.0f}),
                                 body(BodyShape::Sphere, glm::vec3(above), glm::vec3(0.2f))};
  stack[0].color = {0.5f, 0.6f, 0.7f};
  const Image onBody = renderer_->render(withBodies(stack), camera, s);
  save("shadow-body", onBody);
  check(onBody, "box top", glm::dvec3(stack[0].color), above - sun * ((above.y - 0.55) / sun.y),
        glm::dvec3(0.6, 0.55, 0.55));
}

// Smoke (albedo 0: a pure absorber) filling [-1, 1]^3 in front of a sphere body: the body's pixel keeps
// exp(-sigma L) of its radiance, L the path inside the smoke up to the body (the march stops at it).
TEST_F(BodyTest, TheVolumeMarchStopsAtABody) {
  const int n = 120;
  RenderSettings s;
  s.width = s.height = n;
  s.smokeAlbedo = 0.0f;
  s.smokeExtinction = 1.0f;
  const Camera camera = axisCamera(30.0f);
  const std::vector<BodyView> bodies = {body(BodyShape::Sphere, glm::vec3(0.0f), glm::vec3(0.3f))};
  const Image bare = renderer_->render(withBodies(bodies), camera, s);
  const UniformGrid<float> smoke = reference::sampleSdf(33, [](glm::vec3) { return 0.5f; });
  FrameView frame = withBodies(bodies);
  frame.smoke = &smoke;
  const Image veiled = renderer_->render(frame, camera, s);
  save("smoke", veiled);
  // The central ray enters the smoke at z = 1 and meets the sphere at z = 0.3.
  const double want = std::exp(-0.5 * 0.7);
  const glm::dvec3 a = radiance(veiled, n / 2, n / 2), b = radiance(bare, n / 2, n / 2);
  const double got = (a.r + a.g + a.b) / (b.r + b.g + b.b);
  std::printf("[ bodies ] smoke in front of a body: transmittance %.4f, Beer-Lambert to the body %.4f\n", got,
              want);
  EXPECT_NEAR(got, want, 0.03 * want);
}

// 20 spheres in a row: the first 16 drawn, the rest not, and one note on stderr.
TEST_F(BodyTest, DrawsTheFirstSixteenBodies) {
  const int w = 240, h = 60;
  const RenderSettings s = coverageSettings(w, h);
  Camera camera;
  camera.eye = {0.0f, 0.0f, 6.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 20.0f;
  std::vector<BodyView> bodies;
  for (int i = 0; i < 20; ++i)
    bodies.push_back(body(BodyShape::Sphere, {-1.9f + 0.2f * float(i), 0.0f, 0.0f}, glm::vec3(0.07f)));
  const Image background = renderer_->render(FrameView{}, camera, s);
  ::testing::internal::CaptureStderr();
  const Image image = renderer_->render(withBodies(bodies), camera, s);
  const std::string note = ::testing::internal::GetCapturedStderr();
  save("sixteen", image);
  const std::vector<char> mask = drawn(image, background);
  for (int i = 0; i < 20; ++i) {
    int x, y;
    project(camera, w, h, bodies[std::size_t(i)].position, x, y);
    EXPECT_EQ(mask[std::size_t(y) * std::size_t(w) + std::size_t(x)] != 0, i < 16) << "body " << i;
  }
  EXPECT_NE(note.find("20 bodies"), std::string::npos) << note;
}

// With no drawable body (none, or only planes, or bodies switched off) the picture is exactly the one
// without bodies: the shader variant holds no body code.
TEST_F(BodyTest, FramesWithoutDrawableBodiesAreUnchanged) {
  RenderSettings s;
  s.width = 160, s.height = 120;
  Camera camera;
  const LiquidScene liquid;
  const Image none = renderer_->render(liquid.frame({}), camera, s);
  const Image plane =
      renderer_->render(liquid.frame({body(BodyShape::Plane, glm::vec3(0.0f), glm::vec3(1.0f))}), camera, s);
  EXPECT_EQ(none.rgba, plane.rgba);
  s.bodies = false;
  const Image off = renderer_->render(
      liquid.frame({body(BodyShape::Sphere, {0.5f, 0.0f, 0.5f}, glm::vec3(0.3f))}), camera, s);
  EXPECT_EQ(none.rgba, off.rgba);
}

// The shaded variants compile and draw with bodies (without refraction, without the ground shadow, with
// fire), and the debug views, which show the liquid alone, ignore them.
TEST_F(BodyTest, EveryVariantDrawsWithBodies) {
  RenderSettings s;
  s.width = 64, s.height = 48;
  Camera camera;
  const LiquidScene liquid;
  const std::vector<BodyView> bodies = {body(BodyShape::Capsule, {0.5f, 0.0f, 0.5f}, {0.1f, 0.2f, 0.0f}),
                                        body(BodyShape::Tank, {-0.5f, 0.0f, 0.0f}, glm::vec3(0.2f), 0.05f)};
  const UniformGrid<float> hot = reference::sampleSdf(17, [](glm::vec3 p) {
    return 2000.0f * std::max(0.0f, 1.0f - 2.0f * glm::length(p - glm::vec3(0.0f, 0.6f, 0.0f)));
  });
  // (refraction, ground shadow, fire); both on without fire is what the other tests draw.
  const bool cases[][3] = {{false, true, false}, {true, false, false}, {true, true, true}};
  for (const auto& c : cases) {
    s.refraction = c[0], s.groundShadow = c[1];
    FrameView frame = liquid.frame(bodies);
    if (c[2]) frame.temperature = &hot;
    EXPECT_NO_THROW(renderer_->render(frame, camera, s)) << c[0] << c[1] << c[2];
  }
  s = RenderSettings{};
  s.width = 64, s.height = 48;
  for (const RenderView view : {RenderView::Mask, RenderView::Normals, RenderView::Steps}) {
    s.view = view;
    EXPECT_EQ(renderer_->render(liquid.frame(bodies), camera, s).rgba,
              renderer_->render(liquid.frame({}), camera, s).rgba);
  }
}

// The velocity overlay draws an arrow from each body along its velocity (velocity_scale per m/s) and one
// along its spin axis.
TEST_F(BodyTest, VelocityOverlayDrawsBodyArrows) {
  const int w = 240, h = 180;
  RenderSettings s = coverageSettings(w, h);
  s.bodies = false;  // the arrows alone
  Camera camera;
  camera.eye = {0.0f, 0.0f, 4.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  BodyView b = body(BodyShape::Sphere, {-0.5f, -0.3f, 0.0f}, glm::vec3(0.2f));
  b.velocity = {2.0f, 0.0f, 0.0f};
  b.angularVelocity = {0.0f, 5.0f, 0.0f};  // rim speed 1 m/s at r = 0.2
  const std::vector<BodyView> bodies = {b};
  const Image without = renderer_->render(withBodies(bodies), camera, s);
  s.showVelocity = true;
  s.velocityScale = 0.4f;
  const Image with = renderer_->render(withBodies(bodies), camera, s);
  save("arrows", with);
  const std::vector<char> mask = drawn(with, without, 4);
  auto near = [&](glm::vec3 p) {  // something drawn within a pixel of p's image
    int x, y;
    project(camera, w, h, p, x, y);
    bool any = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        any |= mask[std::size_t(y + dy) * std::size_t(w) + std::size_t(x + dx)] != 0;
    return any;
  };
  EXPECT_TRUE(near(b.position + glm::vec3(0.4f, 0.0f, 0.0f)));    // halfway along the 0.8 velocity arrow
  EXPECT_TRUE(near(b.position + glm::vec3(0.0f, 0.2f, 0.0f)));    // halfway along the 0.4 spin arrow
  EXPECT_FALSE(near(b.position + glm::vec3(0.0f, -0.4f, 0.0f)));  // nothing below
  EXPECT_FLOAT_EQ(renderer_->overlayInfo().velocityMax, 2.0f);
}

// Every shape at once, sunlit, with a liquid ball resting in the bowl: no GL error, each body drawn at its
// position, and a picture to look at (body-showcase.png in the build's tests/render).
TEST_F(BodyTest, AllShapesTogether) {
  RenderSettings s;
  s.width = 320, s.height = 180;
  s.groundHeight = -0.5f;
  Camera camera;
  camera.eye = {0.0f, 1.4f, 3.4f};
  camera.target = {0.0f, -0.2f, 0.0f};
  camera.fovYDegrees = 45.0f;
  const glm::quat tilt = glm::angleAxis(0.4f, glm::normalize(glm::vec3(1.0f, 1.0f, 0.0f)));
  std::vector<BodyView> bodies = {
      body(BodyShape::Plane, glm::vec3(0.0f, -0.5f, 0.0f), glm::vec3(1.0f)),
      body(BodyShape::Sphere, {-1.3f, -0.3f, 0.3f}, glm::vec3(0.2f)),
      body(BodyShape::Box, {-0.8f, -0.25f, -0.4f}, {0.2f, 0.25f, 0.15f}, 0.0f, tilt),
      body(BodyShape::Capsule, {-0.4f, -0.3f, 0.5f}, {0.1f, 0.2f, 0.0f}, 0.0f, tilt),
      body(BodyShape::Cylinder, {0.5f, -0.3f, 0.6f}, {0.15f, 0.2f, 0.0f}),
      body(BodyShape::OpenBox, {1.0f, -0.25f, -0.3f}, {0.25f, 0.15f, 0.2f}, 0.04f,
           glm::angleAxis(0.5f, glm::vec3(0.0f, 1.0f, 0.0f))),
      body(BodyShape::Bowl, {0.0f, -0.05f, -0.2f}, {0.4f, 0.0f, 0.0f}, 0.04f),
      body(BodyShape::Tank, {1.4f, -0.2f, 0.5f}, {0.15f, 0.2f, 0.15f}, 0.03f)};
  const glm::vec3 colors[] = {{0.9f, 0.1f, 0.1f}, {0.1f, 0.7f, 0.2f}, {0.9f, 0.7f, 0.1f}, {0.2f, 0.3f, 0.9f},
                              {0.8f, 0.3f, 0.8f}, {0.7f, 0.7f, 0.7f}, {0.2f, 0.8f, 0.8f}};
  for (std::size_t i = 1; i < bodies.size(); ++i) bodies[i].color = colors[i - 1];
  // The liquid fills the bowl's lower half: a ball cut by the bowl's cavity.
  const glm::vec3 bowlCentre = bodies[6].position;
  const UniformGrid<float> sdf = reference::sampleSdf(64, [&](glm::vec3 p) {
    return std::max(glm::length(p - bowlCentre) - 0.39f, p.y - (bowlCentre.y - 0.12f));
  });
  FrameView frame;
  frame.sdf = &sdf;
  frame.hasSurface = true;
  frame.bodies = bodies;
  // Draw times: the fastest of 3 (the first compiles the variant).
  auto fastest = [&](const RenderSettings& settings, Image& image) {
    double ms = 1e30;
    for (int i = 0; i < 4; ++i) {
      image = renderer_->render(frame, camera, settings);
      if (i > 0) ms = std::min(ms, renderer_->lastTimings().drawMs);
    }
    return ms;
  };
  Image image, without;
  const double withMs = fastest(s, image);
  save("showcase", image);
  RenderSettings hidden = s;
  hidden.bodies = false;
  const double withoutMs = fastest(hidden, without);
  std::printf("[ bodies ] showcase %dx%d: draw %.1f ms with 7 bodies, %.1f ms without\n", s.width, s.height,
              withMs, withoutMs);
  const std::vector<char> mask = drawn(image, without, 6);
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    if (i == 6) continue;  // the bowl's centre shows the liquid inside it
    int x, y;
    project(camera, s.width, s.height, bodies[i].position, x, y);
    EXPECT_TRUE(mask[std::size_t(y) * std::size_t(s.width) + std::size_t(x)]) << "body " << i;
  }
}

// A mesh body's distance lattice (what sim/bodies/mesh.h builds) for a sphere of radius r about body-frame
// point c: spacing 1/64 of its diameter, 4 cells beyond its box.
UniformGrid<float> sphereLattice(glm::vec3 c, float r) {
  GridGeometry g;
  g.spacing = 2.0f * r / 64.0f;
  g.origin = c - glm::vec3(r + 4.0f * g.spacing);
  g.shape = {73, 73, 73};
  UniformGrid<float> grid(g);
  for (int k = 0; k < 73; ++k)
    for (int j = 0; j < 73; ++j)
      for (int i = 0; i < 73; ++i) grid.at(i, j, k) = glm::length(grid.position(i, j, k) - c) - r;
  return grid;
}

BodyView meshBody(const UniformGrid<float>& lattice, std::uint64_t id, glm::vec3 position,
                  glm::quat orientation, glm::vec3 halfExtents) {
  BodyView b = body(BodyShape::Mesh, position, halfExtents, 0.0f, orientation);
  b.sdf = &lattice;
  b.sdfId = id;
  return b;
}

// A mesh body (its lattice a 3D texture, sampled in the body's rotated and shifted frame) whose lattice
// holds a sphere covers the sphere's analytic disc, and per pixel the rays that meet the sphere. A lattice
// is uploaded once, and again when its contents change (a new sdfId), which redraws the new shape.
TEST_F(BodyTest, MeshSilhouetteMatchesTheAnalyticProjection) {
  const int n = 200;
  const RenderSettings s = coverageSettings(n, n);
  const Camera camera = axisCamera(40.0f);
  const Image background = renderer_->render(FrameView{}, camera, s);
  // The sphere sits at c in the body's frame; the body is placed so that c lands on the world's origin.
  const glm::vec3 c(0.04f, -0.03f, 0.02f);
  const glm::quat q = glm::angleAxis(0.8f, glm::normalize(glm::vec3(1.0f, 2.0f, 0.5f)));
  const glm::vec3 position = -(q * c);
  const double distance = 3.0, f = 0.5 * n / std::tan(0.5 * 40.0 * 3.14159265358979323846 / 180.0);
  UniformGrid<float> lattice = sphereLattice(c, 0.5f);
  const std::size_t uploads = renderer_->meshUploads();
  for (const float r : {0.5f, 0.3f}) {
    if (r != 0.5f) lattice = sphereLattice(c, r);  // new contents in the same grid object
    const std::vector<BodyView> bodies = {
        meshBody(lattice, r == 0.5f ? 101 : 102, position, q, glm::abs(c) + r)};
    Image image = renderer_->render(withBodies(bodies), camera, s);
    image = renderer_->render(withBodies(bodies), camera, s);  // from the cached texture
    save(r == 0.5f ? "mesh-sphere" : "mesh-sphere-small", image);
    const std::vector<char> truth = truthMask(camera, n, n, [&](glm::dvec3 o, glm::dvec3 d) {
      double t;
      return raySphere(o, d, glm::dvec3(0.0), r, t);
    });
    const Agreement a = agreement(truth, drawn(image, background), n, n);
    // Rays that pass the sphere within the march's hit threshold (a tenth of the pixel's footprint) may be
    // drawn too; none farther out.
    const std::vector<char> mask = drawn(image, background);
    const double pixelAngle = 2.0 * std::tan(0.5 * 40.0 * 3.14159265358979323846 / 180.0) / n;
    long extra = 0, missing = 0, beyondThreshold = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(n) + std::size_t(x);
        missing += truth[i] && !mask[i];
        if (!mask[i] || truth[i]) continue;
        ++extra;
        const glm::dvec3 d = imageRay(camera, n, n, x, y), o(camera.eye);
        const double t = -glm::dot(o, d), pass = glm::length(o + t * d) - r;
        beyondThreshold += pass > 0.1 * pixelAngle * t + 1e-4;
      }
    const double radiusPx = f * std::tan(std::asin(r / distance));
    const double area = 3.14159265358979323846 * radiusPx * radiusPx;
    std::printf(
        "[ bodies ] mesh lattice sphere r = %.1f: %ld px drawn, analytic disc %.1f px (%+.2f%%), per-pixel "
        "truth "
        "%ld; %ld px drawn within the hit threshold of the rim, %ld beyond it, %ld missing; %ld mismatches "
        "off "
        "the rim\n",
        r, a.drawnHits, area, 100.0 * (double(a.drawnHits) / area - 1.0), a.truthHits, extra, beyondThreshold,
        missing, a.interiorMismatches);
    EXPECT_NEAR(double(a.drawnHits), area, 0.02 * area) << r;
    EXPECT_EQ(a.interiorMismatches, 0) << r;
    EXPECT_EQ(beyondThreshold, 0) << r;
    EXPECT_LE(missing, long(0.1 * 2.0 * 3.14159265358979323846 * radiusPx)) << r;
  }
  EXPECT_EQ(renderer_->meshUploads(), uploads + 2);  // one per lattice contents, not per frame
}

// Mesh bodies of at most four distinct lattices are drawn in one frame (one texture each); bodies of a fifth
// are left out, said once on stderr, while bodies sharing a lattice share its texture.
TEST_F(BodyTest, DrawsMeshBodiesOfTheFirstFourLattices) {
  const int w = 240, h = 60;
  const RenderSettings s = coverageSettings(w, h);
  Camera camera;
  camera.eye = {0.0f, 0.0f, 6.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 20.0f;
  std::vector<UniformGrid<float>> lattices;
  for (int i = 0; i < 5; ++i) lattices.push_back(sphereLattice(glm::vec3(0.0f), 0.06f + 0.01f * float(i)));
  std::vector<BodyView> bodies;
  const glm::quat identity(1.0f, 0.0f, 0.0f, 0.0f);
  for (int i = 0; i < 5; ++i)
    bodies.push_back(meshBody(lattices[std::size_t(i)], 200 + std::uint64_t(i),
                              {-1.6f + 0.6f * float(i), 0.0f, 0.0f}, identity, glm::vec3(0.1f)));
  bodies.push_back(meshBody(lattices[0], 200, {1.6f, 0.25f, 0.0f}, identity, glm::vec3(0.1f)));  // shares 0
  const Image background = renderer_->render(FrameView{}, camera, s);
  ::testing::internal::CaptureStderr();
  const Image image = renderer_->render(withBodies(bodies), camera, s);
  const std::string note = ::testing::internal::GetCapturedStderr();
  save("mesh-four", image);
  const std::vector<char> mask = drawn(image, background);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    int x, y;
    project(camera, w, h, bodies[i].position, x, y);
    EXPECT_EQ(mask[std::size_t(y) * std::size_t(w) + std::size_t(x)] != 0, i != 4) << "body " << i;
  }
  EXPECT_NE(note.find("more than 4 distinct meshes"), std::string::npos) << note;
  // A mesh body beside an analytic one, and without a lattice (not drawn, no error).
  std::vector<BodyView> mixed = {bodies[0], body(BodyShape::Box, {0.0f, 0.0f, 0.0f}, glm::vec3(0.1f))};
  BodyView bare = bodies[1];
  bare.sdf = nullptr;
  mixed.push_back(bare);
  const std::vector<char> both = drawn(renderer_->render(withBodies(mixed), camera, s), background);
  for (std::size_t i = 0; i < mixed.size(); ++i) {
    int x, y;
    project(camera, w, h, mixed[i].position, x, y);
    EXPECT_EQ(both[std::size_t(y) * std::size_t(w) + std::size_t(x)] != 0, i != 2) << "mixed " << i;
  }
}

}  // namespace
}  // namespace eddy
