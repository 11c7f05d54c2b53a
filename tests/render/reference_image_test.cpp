// Reference images: each scene of reference_scenes.cpp rendered now against assets/reference/<name>.png, with
// a per-pixel tolerance and a bound on the fraction of pixels beyond it (rounding differs with -march and
// Mesa builds, a changed picture differs in many pixels). The test never writes references; after a
// deliberate change of the picture run scripts/regenerate-reference-images and look at the new PNGs before
// committing.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>

#include "reference_scenes.h"

namespace eddy {
namespace {

constexpr int kChannelTolerance = 12;            // of 255, per channel
constexpr double kMaxDifferingFraction = 0.005;  // pixels with some channel beyond the tolerance

class ReferenceImageTest : public ::testing::TestWithParam<std::string> {
 protected:
  static void SetUpTestSuite() { renderer_ = OffscreenRenderer::create(320, 180).release(); }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  static OffscreenRenderer* renderer_;
};
OffscreenRenderer* ReferenceImageTest::renderer_ = nullptr;

TEST_P(ReferenceImageTest, MatchesTheCommittedPng) {
  const std::string name = GetParam();
  const auto all = reference::scenes();
  const auto scene = std::find_if(all.begin(), all.end(), [&](const auto& s) { return s.name == name; });
  ASSERT_NE(scene, all.end());
  const Image actual = scene->render(*renderer_);
  // Written to the build tree (never to assets/) so a failure can be inspected.
  writePng(std::string(EDDY_BINARY_DIR) + "/tests/render/reference-" + name + "-actual.png", actual);

  const std::string path = std::string(EDDY_ASSET_DIR) + "/reference/" + name + ".png";
  ASSERT_TRUE(std::filesystem::exists(path))
      << path << " is missing: run scripts/regenerate-reference-images";
  const Image expected = readPng(path);
  ASSERT_EQ(expected.width, actual.width);
  ASSERT_EQ(expected.height, actual.height);
  long differing = 0;
  int maxDiff = 0;
  double sumDiff = 0.0;
  for (std::size_t p = 0; p < actual.rgba.size(); p += 4) {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(int(actual.rgba[p + c]) - int(expected.rgba[p + c])));
    differing += worst > kChannelTolerance;
    maxDiff = std::max(maxDiff, worst);
    sumDiff += worst;
  }
  const double pixels = double(actual.width) * actual.height;
  const double fraction = double(differing) / pixels;
  std::printf("[ reference ] %s: max channel diff %d, mean %.3f, %ld px (%.3f%%) beyond %d\n", name.c_str(),
              maxDiff, sumDiff / pixels, differing, 100.0 * fraction, kChannelTolerance);
  EXPECT_LE(fraction, kMaxDifferingFraction)
      << "see " << EDDY_BINARY_DIR << "/tests/render/reference-" << name << "-actual.png against " << path;
}

INSTANTIATE_TEST_SUITE_P(Scenes, ReferenceImageTest, ::testing::Values("sphere", "torus", "blobs-overlays"),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace
}  // namespace eddy
