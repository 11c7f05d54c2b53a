#include "engine/npy.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

#include "engine/error.h"

namespace eddy {
namespace {

std::string headerField(const std::string& header, const std::string& key, const std::string& path) {
  const std::regex re("'" + key + "'\\s*:\\s*('[^']*'|True|False|\\([^)]*\\))");
  std::smatch m;
  if (!std::regex_search(header, m, re))
    throw InputError(describe(path, key, "missing from the .npy header"));
  return m[1].str();
}

}  // namespace

NpyArray readNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(describe(path, "", "cannot open file"));
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0) {
    throw InputError(describe(path, "", "not a NumPy .npy file (bad magic)"));
  }
  const int major = static_cast<unsigned char>(magic[6]);
  std::uint32_t headerLen = 0;
  if (major == 1) {
    unsigned char b[2];
    if (!in.read(reinterpret_cast<char*>(b), 2)) throw InputError(describe(path, "", "truncated header"));
    headerLen = b[0] | (b[1] << 8);
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) throw InputError(describe(path, "", "truncated header"));
    headerLen = b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint32_t(b[3]) << 24);
  } else {
    throw InputError(describe(path, "", "unsupported .npy version " + std::to_string(major)));
  }
  std::string header(headerLen, '\0');
  if (!in.read(header.data(), headerLen)) throw InputError(describe(path, "", "truncated header"));

  const std::string descr = headerField(header, "descr", path);
  if (descr != "'<f4'" && descr != "'=f4'") {
    throw InputError(describe(path, "descr", "dtype " + descr + " is not supported; use float32 ('<f4')"));
  }
  if (headerField(header, "fortran_order", path) != "False") {
    throw InputError(
        describe(path, "fortran_order", "Fortran-ordered arrays are not supported; use C order"));
  }
  NpyArray arr;
  std::string shape = headerField(header, "shape", path);
  std::stringstream ss(shape.substr(1, shape.size() - 2));
  std::string item;
  std::size_t count = 1;
  while (std::getline(ss, item, ',')) {
    if (item.find_first_not_of(" ") == std::string::npos) continue;
    const long long v = std::stoll(item);
    if (v < 0) throw InputError(describe(path, "shape", "negative dimension"));
    arr.shape.push_back(std::size_t(v));
    count *= std::size_t(v);
  }
  arr.data.resize(count);
  if (!in.read(reinterpret_cast<char*>(arr.data.data()), std::streamsize(count * sizeof(float)))) {
    throw InputError(
        describe(path, "", "truncated data: expected " + std::to_string(count) + " float32 values"));
  }
  return arr;
}

void writeNpy(const std::string& path, const std::vector<std::size_t>& shape, const float* data) {
  std::string shapeText = "(";
  std::size_t count = 1;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    shapeText += std::to_string(shape[i]) + (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
    count *= shape[i];
  }
  shapeText += ")";
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shapeText + ", }";
  // Pad with spaces so that magic + length + header + newline is a multiple of 64 bytes.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(describe(path, "", "cannot open for writing"));
  const std::uint16_t len = static_cast<std::uint16_t>(header.size());
  const char lenBytes[2] = {char(len & 0xff), char(len >> 8)};
  out.write("\x93NUMPY\x01\x00", 8);
  out.write(lenBytes, 2);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(data), std::streamsize(count * sizeof(float)));
  if (!out) throw InputError(describe(path, "", "write failed (disk full?)"));
}

UniformGrid<float> readNpyGrid(const std::string& path, float spacing, glm::vec3 origin) {
  NpyArray arr = readNpy(path);
  if (arr.shape.empty() || arr.shape.size() > 3) {
    throw InputError(describe(path, "shape",
                              "expected a 1-, 2- or 3-D array (nz, ny, nx), got " +
                                  std::to_string(arr.shape.size()) + " dimensions"));
  }
  while (arr.shape.size() < 3) arr.shape.insert(arr.shape.begin(), 1);
  for (std::size_t d : arr.shape) {
    if (d == 0 || d > (1u << 20))
      throw InputError(describe(path, "shape", "each dimension must be in [1, 2^20]"));
  }
  GridGeometry g;
  g.shape = {int(arr.shape[2]), int(arr.shape[1]), int(arr.shape[0])};
  g.spacing = spacing;
  g.origin = origin;
  UniformGrid<float> grid;
  grid.reshape(g);
  grid.values() = std::move(arr.data);
  return grid;
}

void writeNpyGrid(const std::string& path, const UniformGrid<float>& grid) {
  writeNpy(path, {std::size_t(grid.nz()), std::size_t(grid.ny()), std::size_t(grid.nx())}, grid.data());
}

}  // namespace eddy
