// Volume rendering against analytic and numerically integrated answers: Beer-Lambert transmittance of a
// uniform smoke in front of the liquid and the background, single scattering of sunlight (albedo, the shadow
// of a dense blob), blackbody emission of hot gas (hue and brightness against temperature), the temperature,
// smoke and flame slices, and frames whose volume fields cannot show rendering exactly as the surface-only
// picture. Pixels are turned back into linear radiance by inverting the shader's tone map (ACES fit, gamma
// 2).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "engine/error.h"
#include "reference_scenes.h"
#include "render/blackbody.h"
#include "render/camera_math.h"
#include "render/colormap.h"
#include "render/render_parameters.h"

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The ray the raymarcher sends through pixel column u and GL row v (bottom-up), pixel centres at +0.5.
glm::dvec3 pixelRay(const Camera& c, int width, int height, double u, double v) {
  glm::vec3 f, r, up;
  cameraBasis(c, f, r, up);
  const double t = tanHalfFov(c), aspect = double(width) / double(height);
  const double nx = u / width * 2.0 - 1.0, ny = v / height * 2.0 - 1.0;
  return glm::normalize(glm::dvec3(f) + nx * t * aspect * glm::dvec3(r) + ny * t * glm::dvec3(up));
}
// The same for image pixel (x, y), rows top first.
glm::dvec3 imageRay(const Camera& c, int width, int height, int x, int y) {
  return pixelRay(c, width, height, x + 0.5, height - 1 - y + 0.5);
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

// Linear radiance of an 8-bit channel: inverse of sqrt(ACES(c * exposure)) (raymarch.frag's toneMap).
double untone(std::uint8_t v, double exposure = 1.0) {
  const double y = (v / 255.0) * (v / 255.0);
  if (y <= 0.0) return 0.0;
  const double a = 2.43 * y - 2.51, b = 0.59 * y - 0.03, c = 0.14 * y;
  return (-b - std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a) / exposure;
}

// Ray interval [near, far] inside the box [lo, hi]; empty when near >= far.
void boxInterval(glm::dvec3 o, glm::dvec3 d, glm::dvec3 lo, glm::dvec3 hi, double& near, double& far) {
  near = 0.0, far = 1e30;
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / (std::abs(d[a]) > 1e-12 ? d[a] : 1e-12);
    double t0 = (lo[a] - o[a]) * inv, t1 = (hi[a] - o[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    near = std::max(near, t0), far = std::min(far, t1);
  }
}

// An n^3 lattice over [-1, 1]^3 holding f(p).
UniformGrid<float> field(int n, const std::function<float(glm::vec3)>& f) {
  return reference::sampleSdf(n, f);
}
// A ball of `value` with a one-cell linear edge (so the sampled field is what the analytic one means).
std::function<float(glm::vec3)> ball(glm::vec3 centre, float radius, float value, float cell) {
  return [=](glm::vec3 p) {
    return value * std::clamp((radius - glm::length(p - centre)) / cell + 0.5f, 0.0f, 1.0f);
  };
}

// Sky, ground and ambient black: only what the volume scatters or emits is left in the picture.
RenderSettings darkWorld(int size) {
  RenderSettings s;
  s.width = s.height = size;
  s.skyZenith = s.skyHorizon = glm::vec3(0.0f);
  s.groundColorA = s.groundColorB = glm::vec3(0.0f);
  s.groundHeight = -2.0f;
  return s;
}

class VolumeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = OffscreenRenderer::create(241, 241).release(); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static OffscreenRenderer* renderer_;
};
OffscreenRenderer* VolumeTest::renderer_ = nullptr;

// A uniform smoke filling [-1, 1]^3 with scattering albedo 0 in front of a liquid ball, the ground and the
// sky: every pixel is the picture without smoke times exp(-sigma L), L the ray's path inside the box up to
// the liquid's surface or the ground (Beer-Lambert). Measured per pixel as the ratio of linear radiances.
TEST_F(VolumeTest, UniformSmokeTransmitsAsBeerLambert) {
  const int n = 241;
  const double radius = 0.4;
  const UniformGrid<float> sdf =
      reference::sampleSdf(64, [&](glm::vec3 p) { return glm::length(p) - float(radius); });
  Camera camera;
  camera.eye = {0.3f, 0.25f, 3.2f};
  camera.target = {0.0f, -0.1f, 0.0f};
  camera.fovYDegrees = 50.0f;
  RenderSettings s;
  s.width = s.height = n;
  s.groundHeight = -1.6f;
  s.smokeAlbedo = 0.0f;
  s.smokeExtinction = 1.0f;
  FrameView plain;
  plain.sdf = &sdf;
  plain.hasSurface = true;
  const Image without = renderer_->render(plain, camera, s);
  for (const float concentration : {0.3f, 0.8f}) {
    const UniformGrid<float> smoke = field(33, [&](glm::vec3) { return concentration; });
    FrameView frame = plain;
    frame.smoke = &smoke;
    const Image with = renderer_->render(frame, camera, s);
    writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/volume-beer-lambert.png", with);
    const double sigma = concentration * s.smokeExtinction;
    double sumError = 0.0, worst = 0.0, lowT = 1.0, highT = 0.0;
    long count = 0, outsideChanged = 0, outside = 0, liquid = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const glm::dvec3 o(camera.eye), d = imageRay(camera, n, n, x, y);
        double near, far;
        boxInterval(o, d, glm::dvec3(-1.0), glm::dvec3(1.0), near, far);
        const std::uint8_t *a = with.pixel(x, y), *b = without.pixel(x, y);
        if (!(far > near)) {  // the ray misses the smoke: the pixel must not change at all
          ++outside;
          outsideChanged += std::memcmp(a, b, 3) != 0;
          continue;
        }
        // The liquid ball (skip rays grazing its silhouette, where the sampled and exact surfaces differ).
        const double bb = glm::dot(o, d), disc = bb * bb - (glm::dot(o, o) - radius * radius);
        if (std::abs(std::sqrt(std::max(glm::dot(o, o) - bb * bb, 0.0)) - radius) < 0.03) continue;
        if (disc > 0.0) far = std::min(far, -bb - std::sqrt(disc)), ++liquid;
        if (d.y < 0.0) far = std::min(far, (s.groundHeight - o.y) / d.y);
        const double expected = std::exp(-sigma * std::max(far - near, 0.0));
        int c = 0;  // the brightest channel of the background: the finest quantisation
        for (int k = 1; k < 3; ++k) c = b[k] > b[c] ? k : c;
        if (b[c] < 90 || a[c] < 40) continue;
        const double measured = untone(a[c]) / untone(b[c]);
        const double error = measured / expected - 1.0;
        sumError += std::abs(error), worst = std::max(worst, std::abs(error)), ++count;
        lowT = std::min(lowT, expected), highT = std::max(highT, expected);
      }
    const double mean = sumError / double(std::max(count, 1L));
    std::printf(
        "[ beer-lambert ] sigma %.2f/m: %ld pixels (%ld through the liquid), exp(-sigma L) in [%.3f, %.3f]; "
        "|measured / exact - 1| mean %.4f, worst %.4f; %ld of %ld pixels off the box changed\n",
        sigma, count, liquid, lowT, highT, mean, worst, outsideChanged, outside);
    EXPECT_GT(count, 10000);
    EXPECT_GT(liquid, 2000);
    EXPECT_LT(lowT, 0.7 * highT);  // paths of many lengths were checked
    EXPECT_LT(mean, 0.01);
    EXPECT_LT(worst, 0.04);
    EXPECT_GT(outside, 1000);
    EXPECT_EQ(outsideChanged, 0);
  }
}

// Single scattering of sunlight (isotropic phase, straight down) by two small smoke balls; a dense ball above
// one of them shades it. Each pixel's radiance is compared with the integral of
// sigma * albedo * sun / (4 pi) * T_sun * T_view along its ray, computed here by fine numerical quadrature
// of the same trilinear field (T_sun by a march straight up through the dense ball).
TEST_F(VolumeTest, ScatteredSunlightFollowsAlbedoAndTheShadowMarch) {
  const int n = 241, lattice = 65;
  const float cell = 2.0f / float(lattice - 1);
  const glm::vec3 dense(-0.45f, 0.35f, 0.0f), shaded(-0.45f, -0.45f, 0.0f), lit(0.45f, -0.45f, 0.0f);
  const auto denseBall = ball(dense, 0.25f, 4.0f, cell), probeA = ball(shaded, 0.15f, 1.5f, cell),
             probeB = ball(lit, 0.15f, 1.5f, cell);
  const UniformGrid<float> smoke =
      field(lattice, [&](glm::vec3 p) { return denseBall(p) + probeA(p) + probeB(p); });
  FrameView frame;
  frame.smoke = &smoke;
  Camera camera;
  camera.eye = {0.0f, -0.2f, 3.5f};
  camera.target = {0.0f, -0.2f, 0.0f};
  camera.fovYDegrees = 40.0f;
  RenderSettings s = darkWorld(n);
  s.sunDirection = {0.0f, 1.0f, 0.0f};
  s.sunColor = glm::vec3(4.0f);
  s.smokeExtinction = 1.0f;
  s.smokeAnisotropy = 0.0f;

  // Expected radiance of a pixel with albedo 1.
  auto expected = [&](int x, int y) {
    const glm::dvec3 o(camera.eye), d = imageRay(camera, n, n, x, y);
    double near, far;
    boxInterval(o, d, glm::dvec3(-1.0), glm::dvec3(1.0), near, far);
    const double ds = 0.002, phase = 1.0 / (4.0 * kPi);
    double radiance = 0.0, view = 1.0;
    for (double t = near + 0.5 * ds; t < far; t += ds) {
      const glm::dvec3 p = o + d * t;
      const double sigma = smoke.sample(glm::vec3(p));
      if (sigma <= 0.0) continue;
      double depth = 0.0;
      for (double h = 0.5 * 0.004; p.y + h < 1.0; h += 0.004)
        depth += smoke.sample(glm::vec3(p + glm::dvec3(0.0, h, 0.0))) * 0.004;
      const double step = std::exp(-sigma * ds);
      radiance += view * (1.0 - step) * s.sunColor.x * phase * std::exp(-depth);
      view *= step;
    }
    return radiance;
  };
  // Mean measured and expected radiance over the 5x5 pixels around a probe's centre.
  auto probe = [&](const Image& image, glm::vec3 centre, double albedo, double& measured, double& predicted) {
    int cx, cy;
    project(camera, n, n, centre, cx, cy);
    measured = predicted = 0.0;
    for (int y = cy - 2; y <= cy + 2; ++y)
      for (int x = cx - 2; x <= cx + 2; ++x) {
        measured += untone(image.pixel(x, y)[1]) / 25.0;
        predicted += albedo * expected(x, y) / 25.0;
      }
  };

  s.smokeAlbedo = 0.0f;
  const Image black = renderer_->render(frame, camera, s);
  long lit0 = 0;
  for (const std::uint8_t v : black.rgba) lit0 += v != 0 && v != 255;  // alpha is 255
  s.smokeAlbedo = 0.4f;
  const Image half = renderer_->render(frame, camera, s);
  s.smokeAlbedo = 0.8f;
  const Image full = renderer_->render(frame, camera, s);
  writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/volume-scattering.png", full);

  double litHalf, litHalfExpected, litFull, litExpected, shadedFull, shadedExpected;
  probe(half, lit, 0.4, litHalf, litHalfExpected);
  probe(full, lit, 0.8, litFull, litExpected);
  probe(full, shaded, 0.8, shadedFull, shadedExpected);
  std::printf(
      "[ scattering ] albedo 0: %ld non-black channels; lit probe albedo 0.4 %.4f (expected %.4f), 0.8 %.4f "
      "(expected %.4f), ratio %.3f; shaded probe %.4f (expected %.4f), shaded / lit %.3f (expected %.3f)\n",
      lit0, litHalf, litHalfExpected, litFull, litExpected, litFull / litHalf, shadedFull, shadedExpected,
      shadedFull / litFull, shadedExpected / litExpected);
  EXPECT_EQ(lit0, 0);  // albedo 0 with a black world: nothing scatters, nothing shows
  EXPECT_NEAR(litFull / litHalf, 2.0, 0.06);
  EXPECT_NEAR(litFull / litExpected, 1.0, 0.05);
  EXPECT_NEAR(litHalf / litHalfExpected, 1.0, 0.05);
  EXPECT_NEAR(shadedFull / shadedExpected, 1.0, 0.08);
  EXPECT_LT(shadedFull, 0.4 * litFull);  // the dense ball's shadow
  EXPECT_NEAR(shadedFull / litFull, shadedExpected / litExpected, 0.03);
}

// A uniformly hot ball of gas (no smoke) in a black world: with fireExponent 0 only the colour changes with
// temperature, and it is the blackbody's; with the default exponent the radiance grows as
// ((T - T_visible) / scale)^4. Both checked against the integral of the emission along the centre ray.
TEST_F(VolumeTest, HotGasGlowsWithTheBlackbodyColourAndGrowsWithTemperature) {
  const int n = 241, lattice = 65;
  const float cell = 2.0f / float(lattice - 1);
  const float ambient = 293.15f;
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 40.0f;
  RenderSettings s = darkWorld(n);
  auto render = [&](float kelvin, glm::dvec3& measured, glm::dvec3& predicted) {
    const UniformGrid<float> temperature =
        field(lattice, ball(glm::vec3(0.0f), 0.4f, kelvin - ambient, cell));
    FrameView frame;
    frame.temperature = &temperature;
    frame.ambientTemperature = ambient;
    const Image image = renderer_->render(frame, camera, s);
    if (kelvin == 3000.0f) writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/volume-fire.png", image);
    measured = predicted = glm::dvec3(0.0);
    for (int y = n / 2 - 1; y <= n / 2 + 1; ++y)
      for (int x = n / 2 - 1; x <= n / 2 + 1; ++x) {
        const std::uint8_t* p = image.pixel(x, y);
        measured += glm::dvec3(untone(p[0]), untone(p[1]), untone(p[2])) / 9.0;
        const glm::dvec3 o(camera.eye), d = imageRay(camera, n, n, x, y);
        const double ds = 0.002;
        for (double t = 2.5; t < 3.5; t += ds) {
          const double kelvinHere = ambient + temperature.sample(glm::vec3(o + d * t));
          const double excess = (kelvinHere - s.fireVisibleTemperature) / s.fireTemperatureScale;
          if (excess > 0.0)
            predicted += s.fireIntensity * std::pow(excess, s.fireExponent) *
                         glm::dvec3(blackbodyColor(kelvinHere)) * ds / 9.0;
        }
      }
  };

  // Hue: the brightest channel near 0.5 (no tone-map saturation), exponent 0.
  s.fireExponent = 0.0f;
  s.fireIntensity = 0.6f;
  double previousRedOverBlue = 1e30, previousGreenOverRed = -1.0;
  for (const float kelvin : {1000.0f, 1500.0f, 2000.0f, 2500.0f, 3000.0f}) {
    glm::dvec3 m, e;
    render(kelvin, m, e);
    const glm::vec3 colour = blackbodyColor(kelvin);
    const double redOverBlue = m.x / std::max(m.z, 1e-4), greenOverRed = m.y / m.x;
    std::printf(
        "[ fire ] %4.0f K: linear RGB (%.4f %.4f %.4f), expected (%.4f %.4f %.4f); R/B %.2f, G/R %.4f "
        "(blackbody G/R %.4f, B/R %.4f)\n",
        kelvin, m.x, m.y, m.z, e.x, e.y, e.z, redOverBlue, greenOverRed, colour.y / colour.x,
        colour.z / colour.x);
    EXPECT_NEAR(m.x / e.x, 1.0, 0.04) << kelvin << " K, red";
    EXPECT_NEAR(m.y, e.y, 0.02 * e.x + 0.004) << kelvin << " K, green";
    EXPECT_NEAR(m.z, e.z, 0.02 * e.x + 0.004) << kelvin << " K, blue";
    EXPECT_GT(greenOverRed, previousGreenOverRed + 0.05) << kelvin << " K: whiter than the cooler ball";
    if (kelvin >= 2000.0f) {  // below ~1900 K the blackbody's blue lies outside sRGB (clipped to 0)
      EXPECT_LT(redOverBlue, 0.7 * previousRedOverBlue) << kelvin << " K: bluer than the cooler ball";
    }
    previousRedOverBlue = redOverBlue, previousGreenOverRed = greenOverRed;
  }

  // Brightness: the default exponent (4), dim enough that 2500 K stays below the tone map's shoulder.
  s.fireExponent = 4.0f;
  s.fireIntensity = 0.12f;
  double previous = 0.0;
  for (const float kelvin : {1500.0f, 2000.0f, 2500.0f}) {
    glm::dvec3 m, e;
    render(kelvin, m, e);
    std::printf("[ fire ] %4.0f K, exponent 4: red %.4f, expected %.4f\n", kelvin, m.x, e.x);
    EXPECT_NEAR(m.x / e.x, 1.0, 0.06) << kelvin << " K";
    EXPECT_GT(m.x, 2.5 * previous);  // ((T - 798) / 1000)^4 grows ~4x per 500 K here
    previous = m.x;
  }
}

// Smoke in front of a hot ball attenuates its glow by the smoke's transmittance (emission is composited like
// everything behind the smoke): albedo 0, a slab of known optical depth between the eye and the ball.
TEST_F(VolumeTest, SmokeInFrontAttenuatesTheGlow) {
  const int n = 241, lattice = 65;
  const float cell = 2.0f / float(lattice - 1), ambient = 293.15f;
  const UniformGrid<float> temperature =
      field(lattice, ball(glm::vec3(0.0f, 0.0f, -0.3f), 0.3f, 2000.0f, cell));
  // Smoke only in z in [0.3, 0.8] (edges one cell wide): optical depth 0.5 * 2.0 = 1 along z.
  const UniformGrid<float> smoke = field(lattice, [&](glm::vec3 p) {
    return 2.0f * std::clamp((0.25f - std::abs(p.z - 0.55f)) / cell + 0.5f, 0.0f, 1.0f);
  });
  FrameView frame;
  frame.temperature = &temperature;
  frame.ambientTemperature = ambient;
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  camera.fovYDegrees = 40.0f;
  RenderSettings s = darkWorld(n);
  s.fireIntensity = 0.5f;
  s.smokeAlbedo = 0.0f;
  s.smokeExtinction = 1.0f;
  const Image bare = renderer_->render(frame, camera, s);
  frame.smoke = &smoke;
  const Image veiled = renderer_->render(frame, camera, s);
  const double ratio = untone(veiled.pixel(n / 2, n / 2)[0]) / untone(bare.pixel(n / 2, n / 2)[0]);
  std::printf("[ fire behind smoke ] red through the slab / bare %.4f (exp(-1) = %.4f)\n", ratio,
              std::exp(-1.0));
  EXPECT_NEAR(ratio, std::exp(-1.0), 0.015);
}

// Temperature, smoke and flame slices show each grid's value through the sequential map over its range.
TEST_F(VolumeTest, SlicesShowTheVolumeFields) {
  GridGeometry g;
  g.shape = {17, 17, 17};
  g.origin = glm::vec3(-1.0f);
  g.spacing = 0.125f;
  UniformGrid<float> temperature(g), smoke(g), flame(g);
  for (int k = 0; k < 17; ++k)
    for (int j = 0; j < 17; ++j)
      for (int i = 0; i < 17; ++i) {
        const glm::vec3 p = temperature.position(i, j, k);
        temperature.at(i, j, k) = 500.0f + 200.0f * p.x;
        smoke.at(i, j, k) = 0.001f * (1.0f + p.y);
        flame.at(i, j, k) = 1e6f * (2.0f + p.x + p.y);
      }
  FrameView frame;
  frame.temperature = &temperature;
  frame.smoke = &smoke;
  frame.flame = &flame;
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  RenderSettings s;
  s.width = s.height = 241;
  s.volumes = false;  // the slice alone
  s.sliceAxis = 2;
  s.slicePosition = 0.5f;
  struct Case {
    SliceField field;
    const UniformGrid<float>* grid;
    float lo, hi;
  };
  for (const Case& c :
       {Case{SliceField::Temperature, &temperature, 300.0f, 700.0f},
        Case{SliceField::Smoke, &smoke, 0.0f, 0.002f}, Case{SliceField::Flame, &flame, 0.0f, 4e6f}}) {
    s.slice = c.field;
    const Image image = renderer_->render(frame, camera, s);
    const OverlayInfo& info = renderer_->overlayInfo();
    ASSERT_TRUE(info.slice);
    EXPECT_NEAR(info.sliceMin, c.lo, 1e-4 * (c.hi - c.lo));
    EXPECT_NEAR(info.sliceMax, c.hi, 1e-4 * (c.hi - c.lo));
    // A pixel a quarter of the way in from the lower left: world (-0.5, -0.5, 0) lies under it.
    int x, y;
    project(camera, 241, 241, glm::vec3(-0.5f, -0.5f, 0.0f), x, y);
    const glm::dvec3 d = imageRay(camera, 241, 241, x, y);
    const glm::dvec3 p = glm::dvec3(camera.eye) + d * (-camera.eye.z / d.z);
    const float value = c.grid->sample(glm::vec3(p));
    const glm::vec3 expected =
        colormap(ColorMap::Viridis, (value - info.sliceMin) / (info.sliceMax - info.sliceMin));
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(image.pixel(x, y)[k], expected[k] * 255.0f, 3.0) << int(c.field) << " channel " << k;
  }
}

// Volume fields that cannot show (switched off, all smoke zero, no temperature above the visible one) leave
// the surface-only picture bit for bit (the volume-free shader variant runs); a visible field does change it.
TEST_F(VolumeTest, InvisibleVolumesLeaveTheSurfacePictureUnchanged) {
  const UniformGrid<float> sdf = reference::sampleSdf(48, [](glm::vec3 p) { return glm::length(p) - 0.5f; });
  const UniformGrid<float> zero = field(33, [](glm::vec3) { return 0.0f; });
  const UniformGrid<float> cold = field(33, [](glm::vec3 p) { return 400.0f * (1.0f - glm::length(p)); });
  const UniformGrid<float> smoke = field(33, ball(glm::vec3(0.3f, 0.2f, 0.6f), 0.3f, 1e-4f, 1.0f / 16.0f));
  Camera camera;
  camera.eye = {0.0f, 0.6f, 2.6f};
  RenderSettings s;
  s.width = s.height = 241;
  FrameView surface;
  surface.sdf = &sdf;
  surface.hasSurface = true;
  const Image reference = renderer_->render(surface, camera, s);

  auto same = [&](const FrameView& frame, const RenderSettings& settings) {
    const Image image = renderer_->render(frame, camera, settings);
    return image.rgba == reference.rgba;
  };
  FrameView visible = surface;
  visible.smoke = &smoke;
  visible.temperature = &cold;  // 693 K at the centre: below the Draper point, no glow
  RenderSettings off = s;
  off.volumes = false;
  EXPECT_TRUE(same(visible, off)) << "volumes off";
  FrameView empty = surface;
  empty.smoke = &zero;
  empty.temperature = &cold;
  empty.flame = &zero;
  EXPECT_TRUE(same(empty, s)) << "zero smoke, cold gas";
  EXPECT_FALSE(same(visible, s)) << "visible smoke must change the picture";
}

// The volume settings are declared render parameters: a scene's "render" object sets them by name, and values
// outside their declared ranges are refused.
TEST(VolumeSettingsTest, AreDeclaredAndRangeChecked) {
  const RenderSettings s = readRenderSettings({{"volumes", false},
                                               {"smoke_extinction", 5.0},
                                               {"smoke_albedo", 0.25},
                                               {"smoke_anisotropy", -0.3},
                                               {"volume_step", 0.5},
                                               {"max_volume_steps", 64},
                                               {"fire_visible_temperature", 900.0},
                                               {"fire_flame_weight", 1.0},
                                               {"slice", "flame"}},
                                              "scene.json");
  EXPECT_FALSE(s.volumes);
  EXPECT_FLOAT_EQ(s.smokeExtinction, 5.0f);
  EXPECT_FLOAT_EQ(s.smokeAlbedo, 0.25f);
  EXPECT_FLOAT_EQ(s.smokeAnisotropy, -0.3f);
  EXPECT_FLOAT_EQ(s.volumeStep, 0.5f);
  EXPECT_EQ(s.maxVolumeSteps, 64);
  EXPECT_FLOAT_EQ(s.fireVisibleTemperature, 900.0f);
  EXPECT_FLOAT_EQ(s.fireFlameWeight, 1.0f);
  EXPECT_EQ(s.slice, SliceField::Flame);
  EXPECT_EQ(readRenderSettings({{"slice", "temperature"}}, "scene.json").slice, SliceField::Temperature);
  EXPECT_EQ(readRenderSettings({{"slice", "smoke"}}, "scene.json").slice, SliceField::Smoke);
  EXPECT_THROW(readRenderSettings({{"smoke_albedo", 1.5}}, "scene.json"), InputError);
  EXPECT_THROW(readRenderSettings({{"smoke_anisotropy", 1.0}}, "scene.json"), InputError);
  EXPECT_THROW(readRenderSettings({{"volume_step", 0.0}}, "scene.json"), InputError);
  EXPECT_THROW(readRenderSettings({{"fire_temperature_scale", 0.0}}, "scene.json"), InputError);
  EXPECT_THROW(readRenderSettings({{"slice", "soot"}}, "scene.json"), InputError);
}

}  // namespace
}  // namespace eddy
