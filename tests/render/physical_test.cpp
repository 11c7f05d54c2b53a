// Physical and numerical checks on rendered pictures: a liquid ball lens shifts the ground's checker edges
// where an exact ray trace with Snell's law puts them; slice overlays show the grid value through the colour
// map; sphere tracing neither passes through a thin sheet nor trusts placeholder far values.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "reference_scenes.h"
#include "render/camera_math.h"
#include "render/colormap.h"

namespace eddy {
namespace {

double luminance(const std::uint8_t* p) {
  return (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 255.0;
}

// The ray the raymarcher sends through pixel column u (continuous, pixel centres at +0.5) and GL row v
// (bottom-up), exactly as raymarch.frag builds it.
glm::dvec3 pixelRay(const Camera& c, int width, int height, double u, double v) {
  glm::vec3 f, r, up;
  cameraBasis(c, f, r, up);
  const double t = tanHalfFov(c), aspect = double(width) / double(height);
  const double nx = u / width * 2.0 - 1.0, ny = v / height * 2.0 - 1.0;
  return glm::normalize(glm::dvec3(f) + nx * t * aspect * glm::dvec3(r) + ny * t * glm::dvec3(up));
}

class PhysicalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = OffscreenRenderer::create(401, 401).release(); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static OffscreenRenderer* renderer_;
};
OffscreenRenderer* PhysicalTest::renderer_ = nullptr;

// A ball of water (n = 1.33, clear) over a checkered ground seen from straight above. The ground lies inside
// the ball lens's focal length, so the squares seen through it are magnified. Along the image row through the
// centre (the plane of symmetry z = 0.05, mid-square, so only x edges cross it) each checker edge must appear
// where the exact two-refraction trace of that pixel's ray puts it.
TEST_F(PhysicalTest, BallLensShiftsTheGroundWhereSnellsLawSays) {
  const glm::dvec3 centre(0.05, 0.0, 0.05);
  const double radius = 0.5, ior = 1.33, groundY = -0.62, checker = 0.1;
  const int n = 401;
  const UniformGrid<float> sdf = reference::sampleSdf(
      112, [&](glm::vec3 p) { return float(glm::length(glm::dvec3(p) - centre) - radius); });
  FrameView frame;
  frame.sdf = &sdf;
  frame.hasSurface = true;
  Camera camera;
  camera.eye = glm::vec3(centre) + glm::vec3(0.0f, 3.0f, 0.0f);
  camera.target = glm::vec3(centre);
  camera.up = {0.0f, 0.0f, -1.0f};
  camera.fovYDegrees = 30.0f;
  RenderSettings s;
  s.width = s.height = n;
  s.refractiveIndex = float(ior);
  s.absorption = 0.0f;
  s.liquidColor = glm::vec3(1.0f);
  s.diffuse = 0.0f;
  s.groundShadow = false;
  s.groundHeight = float(groundY);
  s.checkerSize = float(checker);
  s.sunDirection = {0.0f, 0.5f, 1.0f};  // its highlight falls well off the centre row
  const Image image = renderer_->render(frame, camera, s);
  writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/ball-lens.png", image);

  // Ground x seen through pixel column u of the centre row: exact sphere, Snell at entry and exit.
  const int row = n / 2;  // image row; GL row n - 1 - row is the same for odd n
  auto groundX = [&](double u, bool refract) -> std::optional<double> {
    const glm::dvec3 eye(camera.eye), d = pixelRay(camera, n, n, u, double(n - 1 - row) + 0.5);
    glm::dvec3 o = eye, dir = d;
    if (refract) {
      const glm::dvec3 oc = eye - centre;
      const double b = glm::dot(oc, d), disc = b * b - (glm::dot(oc, oc) - radius * radius);
      if (disc <= 0.0) return std::nullopt;
      const glm::dvec3 p = eye + d * (-b - std::sqrt(disc));
      const glm::dvec3 d1 = glm::refract(d, (p - centre) / radius, 1.0 / ior);
      const glm::dvec3 q = p + d1 * (-2.0 * glm::dot(p - centre, d1));  // the chord's other end
      o = q;
      dir = glm::refract(d1, -(q - centre) / radius, ior);
    }
    if (dir.y >= 0.0) return std::nullopt;
    return (o + dir * ((groundY - o.y) / dir.y)).x;
  };
  // Inner 70% of the disc: near the rim the picture is mostly reflection and the mapping is steep.
  const double pixelRadius =
      0.5 * n / std::tan(15.0 * 3.14159265358979 / 180.0) * std::tan(std::asin(radius / 3.0));
  const double u0 = 0.5 * n - 0.7 * pixelRadius, u1 = 0.5 * n + 0.7 * pixelRadius;

  // Expected edge positions: where groundX crosses a multiple of the checker size (bisection to 1e-4 px).
  struct Edge {
    double expected, straight;
  };
  std::vector<Edge> edges;
  auto crossing = [&](bool refract, double k, double lo, double hi) {
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((*groundX(mid, refract) < k * checker) == (*groundX(lo, refract) < k * checker) ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  for (double u = u0; u + 0.25 <= u1; u += 0.25) {
    const double a = *groundX(u, true), b = *groundX(u + 0.25, true);
    if (std::floor(a / checker) != std::floor(b / checker)) {
      const double k = std::floor(std::max(a, b) / checker);
      // Where the same edge would appear without the liquid (the plain perspective image).
      double lo = 0.0, hi = n;
      const double straight = crossing(false, k, lo, hi);
      edges.push_back({crossing(true, k, u, u + 0.25), straight});
    }
  }
  ASSERT_GE(edges.size(), 4u);

  // Rendered edges: crossings of the luminance midway between the two squares' levels inside the window.
  std::vector<double> lum(n);
  double lo = 1.0, hi = 0.0;
  for (int x = 0; x < n; ++x) {
    lum[std::size_t(x)] = luminance(image.pixel(x, row));
    if (x + 0.5 > u0 && x + 0.5 < u1)
      lo = std::min(lo, lum[std::size_t(x)]), hi = std::max(hi, lum[std::size_t(x)]);
  }
  const double mid = 0.5 * (lo + hi);
  std::vector<double> rendered;
  for (int x = 0; x + 1 < n; ++x) {
    const double a = lum[std::size_t(x)] - mid, b = lum[std::size_t(x + 1)] - mid;
    const double at = x + 0.5 + a / (a - b);  // linear interpolation between pixel centres
    if ((a < 0.0) != (b < 0.0) && at > u0 && at < u1) rendered.push_back(at);
  }
  ASSERT_EQ(rendered.size(), edges.size()) << "checker edges seen through the ball";
  double worst = 0.0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const double error = rendered[i] - edges[i].expected;
    worst = std::max(worst, std::abs(error));
    std::printf(
        "[ snell ] edge %zu: exact trace %.2f px, rendered %.2f px (error %+.2f), without liquid %.2f px "
        "(shift %+.1f px)\n",
        i, edges[i].expected, rendered[i], error, edges[i].straight, edges[i].expected - edges[i].straight);
    // The liquid moves each edge by many pixels; the renderer must put it where Snell's law does.
    EXPECT_GT(std::abs(edges[i].expected - edges[i].straight), 3.0);
  }
  RecordProperty("snell_worst_error_px", std::to_string(worst));
  EXPECT_LT(worst, 0.75);
}

// A linear density field on a z slice seen head-on: each pixel's colour is the colour map of the field value
// at the world point under it, and the colour bar shows the map.
TEST_F(PhysicalTest, SliceColourIsTheGridValueThroughTheColourMap) {
  GridGeometry g;
  g.shape = {33, 33, 33};
  g.origin = glm::vec3(-1.0f);
  g.spacing = 2.0f / 32.0f;
  UniformGrid<float> density(g);
  auto value = [](glm::dvec3 p) { return 2.0 + p.x + 0.5 * p.y + 0.25 * p.z; };
  for (int k = 0; k < 33; ++k)
    for (int j = 0; j < 33; ++j)
      for (int i = 0; i < 33; ++i) density.at(i, j, k) = float(value(glm::dvec3(density.position(i, j, k))));
  UniformGrid<float> sdf = reference::sampleSdf(33, [](glm::vec3 p) { return glm::length(p) - 0.5f; });
  FrameView frame;
  frame.density = &density;
  frame.sdf = &sdf;  // hasSurface false: the liquid is not drawn, the SDF slice still is
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  RenderSettings s;
  s.width = s.height = 401;
  s.slice = SliceField::Density;
  s.sliceAxis = 2;
  s.slicePosition = 0.75f;  // z = 0.5
  const Image image = renderer_->render(frame, camera, s);
  const OverlayInfo& info = renderer_->overlayInfo();
  ASSERT_TRUE(info.slice);
  EXPECT_FLOAT_EQ(info.slicePlane, 0.5f);
  EXPECT_NEAR(info.sliceMin, 2.0 - 1.75, 1e-5);  // automatic range: the grid's [min, max]
  EXPECT_NEAR(info.sliceMax, 2.0 + 1.75, 1e-5);

  int worst = 0, checked = 0;
  for (int y = 20; y < 401; y += 37)
    for (int x = 20; x < 360; x += 37) {  // the colour bar occupies the right edge
      const glm::dvec3 d = pixelRay(camera, 401, 401, x + 0.5, 400 - y + 0.5);
      const glm::dvec3 p = glm::dvec3(camera.eye) + d * ((0.5 - camera.eye.z) / d.z);
      if (std::abs(p.x) > 0.97 || std::abs(p.y) > 0.97) continue;
      const double t = (value(p) - info.sliceMin) / (info.sliceMax - info.sliceMin);
      const glm::vec3 expected = colormap(ColorMap::Viridis, float(t)) * 255.0f;
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(int(image.pixel(x, y)[c]) - int(std::lround(expected[c]))));
      ++checked;
    }
  std::printf("[ slice ] density slice: %d pixels checked, worst channel error %d / 255\n", checked, worst);
  EXPECT_GT(checked, 50);
  EXPECT_LE(worst, 3);

  // Colour bar: t = 0.5 at mid height, 16 px wide at 14..30 px from the right edge, 70% of the height tall.
  const std::uint8_t* bar = image.pixel(401 - 22, 200);
  const glm::vec3 half = colormap(ColorMap::Viridis, 0.5f) * 255.0f;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(bar[c], half[c], 4.0) << "colour bar at t = 0.5, channel " << c;

  // The SDF slice: diverging map, symmetric automatic range, white at the surface.
  s.slice = SliceField::Sdf;
  s.slicePosition = 0.5f;  // z = 0 through the sphere's centre
  const Image sdfImage = renderer_->render(frame, camera, s);
  EXPECT_NEAR(renderer_->overlayInfo().sliceMin, -renderer_->overlayInfo().sliceMax, 1e-6);
  const glm::dvec3 d = pixelRay(camera, 401, 401, 200.5, 200.5);  // the centre: distance -0.5
  ASSERT_NEAR(d.x, 0.0, 1e-9);
  const float tCentre = (-0.5f - renderer_->overlayInfo().sliceMin) /
                        (renderer_->overlayInfo().sliceMax - renderer_->overlayInfo().sliceMin);
  const glm::vec3 inside = colormap(ColorMap::Diverging, tCentre) * 255.0f;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(sdfImage.pixel(200, 200)[c], inside[c], 3.0) << "channel " << c;
}

// A sheet 1.2 cells thick, seen at 12 degrees of grazing incidence, and far values replaced by a huge
// placeholder beyond the clamp: every ray that meets the sheet's mid-plane inside the grid must hit it.
TEST_F(PhysicalTest, SphereTracingNeverPassesThroughAThinSheet) {
  const int n = 64;
  const float h = 2.0f / float(n - 1), band = 4.0f * h;
  const glm::vec3 normal = glm::normalize(glm::vec3(0.1f, 1.0f, 0.05f));
  UniformGrid<float> sdf =
      reference::sampleSdf(n, [&](glm::vec3 p) { return std::abs(glm::dot(p, normal)) - 0.6f * h; });
  for (float& v : sdf.values())
    if (v > band) v = 1e6f;  // what a solver might leave outside its narrow band
  FrameView frame;
  frame.sdf = &sdf;
  frame.hasSurface = true;
  frame.sdfMaxDistance = band;
  Camera camera;
  camera.eye = {0.0f, 0.6f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  camera.fovYDegrees = 40.0f;
  RenderSettings s;
  s.width = s.height = 401;
  s.view = RenderView::Mask;
  const Image mask = renderer_->render(frame, camera, s);
  const float lipschitz = renderer_->measuredLipschitz();
  long expected = 0, missed = 0;
  for (int y = 0; y < 401; ++y)
    for (int x = 0; x < 401; ++x) {
      const glm::dvec3 d = pixelRay(camera, 401, 401, x + 0.5, 400 - y + 0.5);
      const double t =
          -glm::dot(glm::dvec3(camera.eye), glm::dvec3(normal)) / glm::dot(d, glm::dvec3(normal));
      const glm::dvec3 p = glm::dvec3(camera.eye) + d * t;
      if (!(t > 0.0) || std::abs(p.x) > 0.9 || std::abs(p.y) > 0.9 || std::abs(p.z) > 0.9) continue;
      ++expected;
      missed += mask.pixel(x, y)[0] < 128;
    }
  std::printf("[ sheet ] %ld rays meet the sheet, %ld missed it; measured Lipschitz bound %.4f\n", expected,
              missed, lipschitz);
  EXPECT_GT(expected, 10000);
  EXPECT_EQ(missed, 0);
  EXPECT_GE(lipschitz, 1.0f);
  EXPECT_LT(lipschitz, 1.5f);
}

// Normals on a coarse grid (R = 3 cells): both filters must follow the exact sphere's normal, and the
// tricubic B-spline must be no rougher than the trilinear blend, measured as the mean absolute second
// difference (4 px apart, above the 8-bit noise) of the normal image along rows, where a crease at a cell
// face would spike. (On a sphere the trilinear blend of lattice gradients is already smooth to 8 bits; the
// B-spline's gain is a continuous derivative, which this metric only bounds.)
TEST_F(PhysicalTest, NormalFiltersFollowTheExactSphereWithoutCreases) {
  const double radius = 0.5;
  const UniformGrid<float> sdf =
      reference::sampleSdf(13, [&](glm::vec3 p) { return float(glm::length(glm::dvec3(p)) - radius); });
  FrameView frame;
  frame.sdf = &sdf;
  frame.hasSurface = true;
  Camera camera;
  camera.eye = {0.3f, 0.4f, 2.0f};
  camera.fovYDegrees = 40.0f;
  RenderSettings s;
  s.width = s.height = 401;
  s.view = RenderView::Normals;
  double roughness[2], angle[2];
  for (const int tricubic : {0, 1}) {
    s.normalFilter = tricubic ? NormalFilter::Tricubic : NormalFilter::Trilinear;
    const Image image = renderer_->render(frame, camera, s);
    double sumSecond = 0.0, sumAngle = 0.0;
    long count = 0;
    for (int y = 0; y < 401; ++y)
      for (int x = 4; x + 4 < 401; ++x) {
        // Only well inside the disc (the exact sphere's ray hits at < 0.8 R off its axis) so no edge is
        // counted.
        const glm::dvec3 eye(camera.eye), d = pixelRay(camera, 401, 401, x + 0.5, 400 - y + 0.5);
        const double b = glm::dot(eye, d), disc = b * b - (glm::dot(eye, eye) - radius * radius);
        if (disc < (1.0 - 0.8 * 0.8) * radius * radius) continue;
        const glm::dvec3 exact = (eye + d * (-b - std::sqrt(disc))) / radius;
        auto normal = [&](int xx) {
          const std::uint8_t* p = image.pixel(xx, y);
          return glm::dvec3(p[0], p[1], p[2]) / 255.0 * 2.0 - 1.0;
        };
        sumSecond += glm::length(normal(x - 4) - 2.0 * normal(x) + normal(x + 4));
        sumAngle += std::acos(std::clamp(glm::dot(glm::normalize(normal(x)), exact), -1.0, 1.0));
        ++count;
      }
    ASSERT_GT(count, 10000);
    roughness[tricubic] = sumSecond / double(count);
    angle[tricubic] = sumAngle / double(count) * 180.0 / 3.14159265358979;
    writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/normals-" + (tricubic ? "tricubic" : "trilinear") +
                 ".png",
             image);
  }
  std::printf(
      "[ normals ] 13^3 sphere (R = 3 cells): mean |2nd difference| trilinear %.5f, tricubic %.5f; mean "
      "angle to exact normal trilinear %.2f deg, tricubic %.2f deg\n",
      roughness[0], roughness[1], angle[0], angle[1]);
  EXPECT_LT(roughness[1], 1.05 * roughness[0]);
  EXPECT_LT(angle[0], 1.0);
  EXPECT_LT(angle[1], 1.0);
}

// Overlays land where the raymarcher's projection puts world points, in the colour map's colour: a vorton at
// a known point, velocity arrows on a slice plane, and the grid's bounds.
TEST_F(PhysicalTest, OverlaysDrawAtTheProjectedPointsInTheirColours) {
  Camera camera;
  camera.eye = {0.0f, 0.0f, 3.0f};
  camera.target = {0.0f, 0.0f, 0.0f};
  const std::vector<glm::vec3> vortons = {{0.3f, -0.2f, 0.0f}, {-0.4f, 0.3f, 0.2f}};
  const std::vector<float> omega = {2.0f, 8.0f};
  FrameView frame;
  frame.vortonPositions = vortons;
  frame.vortonVorticity = omega;
  RenderSettings s;
  s.width = s.height = 401;
  s.showVortons = true;
  s.vortonPointSize = 7.0f;
  const Image image = renderer_->render(frame, camera, s);
  EXPECT_FLOAT_EQ(renderer_->overlayInfo().vortonOmegaMax, 8.0f);  // automatic: the frame's maximum
  for (std::size_t i = 0; i < vortons.size(); ++i) {
    // Pixel of the point by the same projection the rays use (inverse of pixelRay).
    glm::vec3 f, r, u;
    cameraBasis(camera, f, r, u);
    const glm::vec3 rel = vortons[i] - camera.eye;
    const float t = tanHalfFov(camera), z = glm::dot(rel, f);
    const double px = (glm::dot(rel, r) / (z * t) * 0.5 + 0.5) * 401.0;
    const double py = 401.0 - (glm::dot(rel, u) / (z * t) * 0.5 + 0.5) * 401.0;  // image rows top first
    const std::uint8_t* p = image.pixel(int(px), int(py));
    const glm::vec3 expected = colormap(ColorMap::Viridis, omega[i] / 8.0f) * 255.0f;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], expected[c], 2.0) << "vorton " << i << " channel " << c;
  }

  // Uniform flow along +x on the z = 0 plane of a grid: arrows from lattice points, coloured at the top of
  // the map (every speed is the maximum); bounds in white.
  GridGeometry g;
  g.shape = {9, 9, 9};
  g.origin = glm::vec3(-1.0f);
  g.spacing = 0.25f;
  const UniformGrid<glm::vec3> velocity(g, glm::vec3(2.0f, 0.0f, 0.0f));
  const UniformGrid<float> density(g, 1.0f);
  FrameView flow;
  flow.velocity = &velocity;
  flow.density = &density;
  RenderSettings v;
  v.width = v.height = 401;
  v.showVelocity = true;
  v.velocityStride = 2;
  v.velocityScale = 0.1f;
  v.showBounds = true;
  const Image arrows = renderer_->render(flow, camera, v);
  EXPECT_FLOAT_EQ(renderer_->overlayInfo().velocityMax, 2.0f);
  const glm::vec3 top = colormap(ColorMap::Viridis, 1.0f) * 255.0f;
  long arrowPixels = 0, white = 0;
  for (std::size_t p = 0; p < arrows.rgba.size(); p += 4) {
    const std::uint8_t* q = &arrows.rgba[p];
    arrowPixels +=
        std::abs(q[0] - top.x) < 2.0f && std::abs(q[1] - top.y) < 2.0f && std::abs(q[2] - top.z) < 2.0f;
    white += q[0] == 255 && q[1] == 255 && q[2] == 255;
  }
  std::printf("[ overlays ] %ld arrow pixels, %ld bounds pixels\n", arrowPixels, white);
  EXPECT_GT(arrowPixels, 25 * 10);  // 5 x 5 arrows, each ~20 px long at this distance
  EXPECT_GT(white, 4 * 150);        // the box's front and back squares at least
}

}  // namespace
}  // namespace eddy
