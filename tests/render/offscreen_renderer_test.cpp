// OffscreenRenderer through OSMesa: the silhouette of an exact sphere SDF against the analytic projection,
// shading and debug views against known geometry, frames without a surface, and GL errors for bad sizes.
#include "render/offscreen_renderer.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>

#include <glm/vec2.hpp>
#include <gtest/gtest.h>

#include "engine/frame_view.h"
#include "engine/uniform_grid.h"

// Under LeakSanitizer: libOSMesa keeps a few hundred bytes of per-size framebuffer state for the life of the
// process (allocated in OSMesaMakeCurrent); that is Mesa's, not ours, so only it is suppressed.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\n";
}

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Exact signed distance to a sphere sampled on an n^3 grid spanning [-1, 1]^3.
UniformGrid<float> sphereSdf(int n, glm::vec3 centre, float radius) {
  GridGeometry g;
  g.shape = {n, n, n};
  g.origin = glm::vec3(-1.0f);
  g.spacing = 2.0f / float(n - 1);
  UniformGrid<float> grid(g);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) grid.at(i, j, k) = glm::length(grid.position(i, j, k) - centre) - radius;
  return grid;
}

FrameView viewOf(const UniformGrid<float>& sdf) {
  FrameView frame;
  frame.sdf = &sdf;
  frame.hasSurface = true;
  frame.sdfMaxDistance = 4.0f;
  return frame;
}

// Camera on the +z axis looking at the origin: a sphere centred there projects to a disc at the image centre.
Camera axisCamera(float distance, float fovY) {
  Camera c;
  c.eye = {0.0f, 0.0f, distance};
  c.target = {0.0f, 0.0f, 0.0f};
  c.up = {0.0f, 1.0f, 0.0f};
  c.fovYDegrees = fovY;
  return c;
}

// Pixel radius of the disc a sphere of radius r at distance d projects to: f * tan(asin(r / d)).
double projectedRadius(double r, double d, double fovYDegrees, int height) {
  const double f = 0.5 * height / std::tan(0.5 * fovYDegrees * kPi / 180.0);
  return f * std::tan(std::asin(r / d));
}

double luminance(const std::uint8_t* p) {
  return (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 255.0;
}

struct Coverage {
  long count = 0;
  double cx = 0.0, cy = 0.0;  // centroid in pixel-centre coordinates
};

Coverage coverage(const Image& mask) {
  Coverage c;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.pixel(x, y)[0] > 127) {
        ++c.count;
        c.cx += x + 0.5;
        c.cy += y + 0.5;
      }
  if (c.count) c.cx /= double(c.count), c.cy /= double(c.count);
  return c;
}

class OffscreenRendererTest : public ::testing::Test {
 protected:
  // One context for the whole suite: creating it and compiling the shaders costs more than a frame.
  static void SetUpTestSuite() { renderer_ = OffscreenRenderer::create(640, 360).release(); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static OffscreenRenderer* renderer_;
};
OffscreenRenderer* OffscreenRendererTest::renderer_ = nullptr;

TEST_F(OffscreenRendererTest, ReportsACoreContextVersion) {
  const std::string version = renderer_->glVersion();
  ASSERT_FALSE(version.empty());
  EXPECT_TRUE(version.rfind("4.", 0) == 0 || version.rfind("3.3", 0) == 0) << version;
}

struct DiscCase {
  int gridN;
  float radius, distance, fovY;
  int width, height;
};

void PrintTo(const DiscCase& c, std::ostream* os) {
  *os << "grid " << c.gridN << "^3, r " << c.radius << " at " << c.distance << ", fov " << c.fovY << ", "
      << c.width << "x" << c.height;
}

class SilhouetteTest : public OffscreenRendererTest, public ::testing::WithParamInterface<DiscCase> {};

TEST_P(SilhouetteTest, CoveredPixelsMatchTheProjectedDisc) {
  const DiscCase c = GetParam();
  const UniformGrid<float> sdf = sphereSdf(c.gridN, glm::vec3(0.0f), c.radius);
  RenderSettings settings;
  settings.width = c.width;
  settings.height = c.height;
  settings.view = RenderView::Mask;
  const Image mask = renderer_->render(viewOf(sdf), axisCamera(c.distance, c.fovY), settings);
  ASSERT_EQ(mask.width, c.width);
  ASSERT_EQ(mask.height, c.height);

  const Coverage got = coverage(mask);
  const double radius = projectedRadius(c.radius, c.distance, c.fovY, c.height);
  const double expected = kPi * radius * radius;
  const double error = (double(got.count) - expected) / expected;
  RecordProperty("coverage_error_percent", std::to_string(100.0 * error));
  std::printf(
      "[ disc ] grid %d^3 r=%.2f d=%.2f %dx%d: %ld px covered, analytic %.1f px (radius %.2f px), "
      "error %+.3f%%\n",
      c.gridN, c.radius, c.distance, c.width, c.height, got.count, expected, radius, 100.0 * error);
  EXPECT_LT(std::abs(error), 0.03);
  // And it sits where projection puts it: at the image centre.
  EXPECT_NEAR(got.cx, 0.5 * c.width, 0.5);
  EXPECT_NEAR(got.cy, 0.5 * c.height, 0.5);
}

INSTANTIATE_TEST_SUITE_P(Spheres, SilhouetteTest,
                         ::testing::Values(DiscCase{64, 0.5f, 3.0f, 45.0f, 640, 360},
                                           DiscCase{64, 0.8f, 2.5f, 60.0f, 320, 240},
                                           DiscCase{48, 0.3f, 4.0f, 30.0f, 400, 400},
                                           // The eye inside the grid box: rays start at the eye, not the box.
                                           DiscCase{64, 0.5f, 0.9f, 90.0f, 640, 360}),
                         [](const ::testing::TestParamInfo<DiscCase>& info) {
                           const DiscCase& c = info.param;
                           return "grid" + std::to_string(c.gridN) + "_" + std::to_string(c.width) + "x" +
                                  std::to_string(c.height) + "_d" + std::to_string(int(c.distance * 10));
                         });

TEST_F(OffscreenRendererTest, ReuploadsAChangedSdfOfTheSameShape) {
  RenderSettings settings;
  settings.view = RenderView::Mask;
  const Camera camera = axisCamera(3.0f, 45.0f);
  const UniformGrid<float> small = sphereSdf(64, glm::vec3(0.0f), 0.3f);
  const UniformGrid<float> large = sphereSdf(64, glm::vec3(0.0f), 0.6f);
  const long a = coverage(renderer_->render(viewOf(small), camera, settings)).count;
  const long b = coverage(renderer_->render(viewOf(large), camera, settings)).count;
  for (const auto& [count, r] : {std::pair{a, 0.3}, std::pair{b, 0.6}}) {
    const double rp = projectedRadius(r, 3.0, 45.0, settings.height);
    EXPECT_NEAR(double(count), kPi * rp * rp, 0.03 * kPi * rp * rp) << "radius " << r;
  }
}

TEST_F(OffscreenRendererTest, ShadedSphereIsNotBlankAndShadingVaries) {
  const UniformGrid<float> sdf = sphereSdf(64, glm::vec3(0.0f), 0.5f);
  const FrameView frame = viewOf(sdf);
  const Camera camera = axisCamera(3.0f, 45.0f);
  RenderSettings settings;
  settings.view = RenderView::Mask;
  const Image mask = renderer_->render(frame, camera, settings);
  settings.view = RenderView::Shaded;
  const Image shaded = renderer_->render(frame, camera, settings);
  writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/sphere-shaded.png", shaded);

  double sum = 0.0, sumSq = 0.0, frameMin = 1.0, frameMax = 0.0;
  long n = 0;
  for (int y = 0; y < shaded.height; ++y)
    for (int x = 0; x < shaded.width; ++x) {
      const double l = luminance(shaded.pixel(x, y));
      frameMin = std::min(frameMin, l);
      frameMax = std::max(frameMax, l);
      EXPECT_EQ(shaded.pixel(x, y)[3], 255);
      if (mask.pixel(x, y)[0] > 127) {
        sum += l;
        sumSq += l * l;
        ++n;
      }
    }
  ASSERT_GT(n, 1000);
  const double mean = sum / double(n), stddev = std::sqrt(std::max(0.0, sumSq / double(n) - mean * mean));
  std::printf("[ shade ] frame luminance [%.3f, %.3f]; liquid mean %.3f, std-dev %.3f over %ld px\n",
              frameMin, frameMax, mean, stddev, n);
  EXPECT_GT(frameMax - frameMin, 0.3);  // not blank
  EXPECT_GT(stddev, 0.03);              // highlights, Fresnel and refraction vary across the sphere

  // Opaque body: Lambert shading makes the side facing the sun brighter than the side facing away.
  settings.refraction = false;
  const Image opaque = renderer_->render(frame, camera, settings);
  const glm::vec3 sun = glm::normalize(settings.sunDirection);
  const glm::vec2 toSun = glm::normalize(glm::vec2(sun.x, -sun.y));  // image y grows downwards
  const double r = 0.6 * projectedRadius(0.5, 3.0, 45.0, settings.height);
  auto at = [&](double sign) {
    return luminance(opaque.pixel(int(0.5 * opaque.width + sign * r * toSun.x),
                                  int(0.5 * opaque.height + sign * r * toSun.y)));
  };
  std::printf("[ shade ] opaque sphere: sunlit side %.3f, far side %.3f\n", at(1.0), at(-1.0));
  EXPECT_GT(at(1.0), at(-1.0) + 0.1);
}

TEST_F(OffscreenRendererTest, AbsorptionDarkensTheLightThroughTheLiquid) {
  // At normal incidence water reflects ~2% (Fresnel), so the sphere's centre shows mostly transmitted light:
  // clear liquid lets the background through, a strongly absorbing one leaves only reflection and the body
  // term.
  const UniformGrid<float> sdf = sphereSdf(64, glm::vec3(0.0f), 0.5f);
  RenderSettings settings;
  settings.liquidColor = {0.5f, 0.5f, 0.5f};
  auto centre = [&](float absorption) {
    settings.absorption = absorption;
    const Image image = renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings);
    return luminance(image.pixel(image.width / 2, image.height / 2));
  };
  const double clear = centre(0.0f), thin = centre(0.5f), thick = centre(20.0f);
  std::printf("[ absorb ] centre luminance: clear %.3f, absorption 0.5 %.3f, absorption 20 %.3f\n", clear,
              thin, thick);
  EXPECT_GT(clear, thin + 0.05);
  EXPECT_GT(thin, thick + 0.05);
  EXPECT_LT(thick, 0.35);  // little more than the 2% reflection and the diffuse body remain
}

TEST_F(OffscreenRendererTest, NormalViewFacesTheCameraAtTheSphereCentre) {
  const UniformGrid<float> sdf = sphereSdf(64, glm::vec3(0.0f), 0.5f);
  RenderSettings settings;
  settings.view = RenderView::Normals;
  const Image image = renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings);
  // The visible pole of the sphere has normal (0, 0, 1): colour (0.5, 0.5, 1).
  const std::uint8_t* centre = image.pixel(image.width / 2, image.height / 2);
  EXPECT_NEAR(centre[0], 128, 6);
  EXPECT_NEAR(centre[1], 128, 6);
  EXPECT_GE(centre[2], 250);
  // Right of centre the normal leans +x, above centre +y (the image is top row first).
  EXPECT_GT(image.pixel(image.width / 2 + 50, image.height / 2)[0], 170);
  EXPECT_GT(image.pixel(image.width / 2, image.height / 2 - 50)[1], 170);
}

TEST_F(OffscreenRendererTest, StepViewMarksTracedPixels) {
  const UniformGrid<float> sdf = sphereSdf(32, glm::vec3(0.0f), 0.5f);
  RenderSettings settings;
  settings.view = RenderView::Steps;
  const Image image = renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings);
  const std::uint8_t* centre = image.pixel(image.width / 2, image.height / 2);
  EXPECT_GT(int(centre[0]) + centre[1] + centre[2], 0);  // traced: coloured
  const std::uint8_t* corner = image.pixel(0, 0);
  EXPECT_EQ(int(corner[0]) + corner[1] + corner[2], 0);  // outside the grid box: no steps
}

// Sky above, ground below, nothing black (a NaN would come out as 0) and nothing of the liquid.
void expectSkyAndGround(const Image& image) {
  const std::uint8_t* sky = image.pixel(image.width / 2, 0);
  EXPECT_GT(sky[2], sky[0]) << "top of the frame should be blue sky";
  const std::uint8_t* ground = image.pixel(image.width / 2, image.height - 1);
  EXPECT_LT(std::abs(int(ground[0]) - int(ground[1])), 40) << "bottom of the frame should be grey ground";
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.pixel(x, y);
      ASSERT_GT(int(p[0]) + p[1] + p[2], 0) << "black pixel at " << x << "," << y;
      ASSERT_EQ(p[3], 255);
    }
}

TEST_F(OffscreenRendererTest, NoSurfaceDrawsSkyAndGround) {
  Camera camera = axisCamera(3.0f, 45.0f);
  camera.eye.y = 0.5f;  // look slightly down so the horizon is in the frame
  RenderSettings settings;
  settings.width = 320;
  settings.height = 180;

  const Image noGrid = renderer_->render(FrameView{}, camera, settings);
  expectSkyAndGround(noGrid);

  // A placeholder grid with hasSurface = false must be ignored even if its values would show a sphere.
  const UniformGrid<float> sdf = sphereSdf(16, glm::vec3(0.0f), 0.5f);
  FrameView placeholder = viewOf(sdf);
  placeholder.hasSurface = false;
  const Image flagged = renderer_->render(placeholder, camera, settings);
  expectSkyAndGround(flagged);
  EXPECT_EQ(flagged.rgba, noGrid.rgba);

  settings.view = RenderView::Mask;
  EXPECT_EQ(coverage(renderer_->render(placeholder, camera, settings)).count, 0);
}

TEST_F(OffscreenRendererTest, ResizesToTheSettingsSize) {
  const UniformGrid<float> sdf = sphereSdf(32, glm::vec3(0.0f), 0.5f);
  RenderSettings settings;
  for (const auto& [w, h] : {std::pair{160, 90}, std::pair{333, 77}, std::pair{640, 360}}) {
    settings.width = w;
    settings.height = h;
    const Image image = renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings);
    EXPECT_EQ(image.width, w);
    EXPECT_EQ(image.height, h);
    EXPECT_EQ(image.rgba.size(), std::size_t(w) * std::size_t(h) * 4);
  }
}

TEST_F(OffscreenRendererTest, InvalidRenderSizeThrowsAndLeavesTheRendererUsable) {
  const UniformGrid<float> sdf = sphereSdf(16, glm::vec3(0.0f), 0.5f);
  RenderSettings settings;
  settings.width = 0;
  EXPECT_THROW(renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings), GlUnavailableError);
  settings.width = 100000;
  settings.height = 100000;
  EXPECT_THROW(renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings), GlUnavailableError);
  settings.width = 64;
  settings.height = 48;
  EXPECT_EQ(renderer_->render(viewOf(sdf), axisCamera(3.0f, 45.0f), settings).width, 64);
}

TEST(OffscreenRendererCreate, InvalidSizesThrowGlUnavailableWithAClearMessage) {
  for (const auto& [w, h] : {std::pair{0, 100}, std::pair{100, -1}, std::pair{100000, 100000}}) {
    try {
      OffscreenRenderer::create(w, h);
      ADD_FAILURE() << "create(" << w << ", " << h << ") did not throw";
    } catch (const GlUnavailableError& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(w) + "x" + std::to_string(h)), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace eddy
