#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/image.h"
#include "engine/npy.h"

namespace eddy {
namespace {

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("eddy_test_" + name)).string();
}

TEST(Npy, RoundTripKeepsShapeOrderAndValues) {
  GridGeometry g;
  g.shape = {5, 3, 2};
  g.spacing = 0.25f;
  UniformGrid<float> grid(g);
  for (std::size_t i = 0; i < grid.size(); ++i) grid[i] = float(i) * 0.5f - 3.0f;
  const std::string path = tempPath("roundtrip.npy");
  writeNpyGrid(path, grid);
  const NpyArray raw = readNpy(path);
  ASSERT_EQ(raw.shape, (std::vector<std::size_t>{2, 3, 5}));  // (nz, ny, nx)
  const UniformGrid<float> back = readNpyGrid(path, 0.25f);
  EXPECT_EQ(back.shape(), g.shape);
  EXPECT_EQ(back.values(), grid.values());
  // NumPy's header is padded so the data starts on a 64-byte boundary.
  EXPECT_EQ((std::filesystem::file_size(path) - grid.size() * 4) % 64, 0u);
  std::filesystem::remove(path);
}

TEST(Npy, RejectsWrongDtypeAndTruncatedFiles) {
  const std::string path = tempPath("bad.npy");
  {
    std::ofstream out(path, std::ios::binary);
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }";
    header.append(128 - 10 - header.size() - 1, ' ');
    header += '\n';
    const char len[2] = {char(header.size()), 0};
    out.write("\x93NUMPY\x01\x00", 8);
    out.write(len, 2);
    out << header;
  }
  try {
    readNpy(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("float32"), std::string::npos) << e.what();
  }
  const float values[4] = {1, 2, 3, 4};
  writeNpy(path, {4}, values);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 4);
  EXPECT_THROW(readNpy(path), InputError);
  { std::ofstream(path) << "not numpy"; }
  EXPECT_THROW(readNpy(path), InputError);
  std::filesystem::remove(path);
  EXPECT_THROW(readNpy(path), InputError);
}

TEST(Image, PngRoundTripAndFlip) {
  Image img(3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = std::uint8_t(10 * x);
      p[1] = std::uint8_t(100 * y);
      p[2] = 7;
      p[3] = 255;
    }
  const std::string path = tempPath("img.png");
  writePng(path, img);
  const Image back = readPng(path);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_EQ(back.rgba, img.rgba);
  Image flipped = img;
  flipped.flipVertically();
  EXPECT_EQ(flipped.pixel(1, 0)[1], 100);
  EXPECT_EQ(flipped.pixel(1, 1)[1], 0);
  std::filesystem::remove(path);
  EXPECT_THROW(writePng("/nonexistent/dir/x.png", img), OutputError);
}

}  // namespace
}  // namespace eddy
