#include "engine/npy.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "engine/error.h"
#include "engine/memory.h"

namespace eddy {
namespace {

// The header is a Python dict literal: {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }.
// A hand-written scanner (no regex: std::regex recurses per character and overflows the stack on long
// headers) that reads string, True/False and tuple-of-integer values.
class HeaderScanner {
 public:
  HeaderScanner(const std::string& text, const std::string& path) : s_(text), path_(path) {}

  // key -> value text: strings keep their quotes, tuples their parentheses.
  std::map<std::string, std::string> dict() {
    std::map<std::string, std::string> out;
    skipSpace();
    expect('{');
    for (;;) {
      skipSpace();
      if (peek() == '}') break;
      const std::string key = quoted();
      skipSpace();
      expect(':');
      skipSpace();
      out[key] = value();
      skipSpace();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skipSpace();
      if (peek() != '}') fail("expected ',' or '}'");
    }
    return out;
  }

 private:
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\t' || s_[pos_] == '\r'))
      ++pos_;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(describe(path_, "header",
                              "malformed .npy header at byte " + std::to_string(pos_) + ": " + what +
                                  " (header starts " + excerpt(s_) + ")"));
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string quoted() {
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted key");
    const std::size_t end = s_.find(q, pos_ + 1);
    if (end == std::string::npos) fail("unterminated string");
    std::string r = s_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    return r;
  }
  std::string value() {
    const std::size_t start = pos_;
    const char c = peek();
    if (c == '\'' || c == '"') {
      quoted();
    } else if (c == '(') {
      const std::size_t end = s_.find(')', pos_);
      if (end == std::string::npos) fail("unterminated tuple");
      pos_ = end + 1;
    } else if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
    } else if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
    } else {
      fail("expected a string, True, False or a tuple");
    }
    return s_.substr(start, pos_ - start);
  }

  const std::string& s_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

// "(nz, ny, nx)" -> dimensions; each entry a non-negative decimal integer (Python 2's "3L" accepted).
std::vector<std::size_t> parseShape(const std::string& tuple, const std::string& path) {
  std::vector<std::string> items;
  const std::string inner = tuple.substr(1, tuple.size() - 2);
  for (std::size_t pos = 0;;) {
    const std::size_t end = std::min(inner.find(',', pos), inner.size());
    const std::size_t a = inner.find_first_not_of(" \t\n", pos);
    const std::size_t b = inner.find_last_not_of(" \t\n", end == 0 ? 0 : end - 1);
    items.push_back(a < end && b != std::string::npos && b >= a ? inner.substr(a, b - a + 1) : std::string());
    if (items.size() > kNpyMaxDimensions + 1) {
      throw InputError(
          describe(path, "shape", "more than " + std::to_string(kNpyMaxDimensions) + " dimensions"));
    }
    if (end == inner.size()) break;
    pos = end + 1;
  }
  if (items.size() == 1 && items[0].empty()) return {};            // "()": a scalar
  if (items.size() > 1 && items.back().empty()) items.pop_back();  // "(n,)"
  if (items.size() > kNpyMaxDimensions) {
    throw InputError(
        describe(path, "shape", "more than " + std::to_string(kNpyMaxDimensions) + " dimensions"));
  }
  std::vector<std::size_t> shape;
  for (std::string item : items) {
    if (item.size() > 1 && (item.back() == 'L' || item.back() == 'l')) item.pop_back();
    std::uint64_t v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec == std::errc::invalid_argument || ptr != item.data() + item.size()) {
      throw InputError(
          describe(path, "shape",
                   "'" + excerpt(item) + "' is not a non-negative integer dimension in " + excerpt(tuple)));
    }
    if (ec == std::errc::result_out_of_range)
      throw InputError(describe(path, "shape", "dimension " + excerpt(item) + " is too large"));
    shape.push_back(std::size_t(v));
  }
  return shape;
}

void readExact(std::istream& in, char* out, std::size_t n, const std::string& path, const char* what) {
  if (!in.read(out, std::streamsize(n)))
    throw InputError(describe(path, "", std::string("truncated ") + what));
}

}  // namespace

NpyArray readNpy(std::istream& in, std::uint64_t size, const std::string& path) {
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0) {
    throw InputError(describe(path, "", "not a NumPy .npy file (bad magic)"));
  }
  const int major = static_cast<unsigned char>(magic[6]);
  std::uint32_t headerLen = 0;
  std::uint64_t prefix = 8;
  if (major == 1) {
    unsigned char b[2];
    readExact(in, reinterpret_cast<char*>(b), 2, path, "header");
    headerLen = b[0] | (b[1] << 8);
    prefix += 2;
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    readExact(in, reinterpret_cast<char*>(b), 4, path, "header");
    headerLen = b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint32_t(b[3]) << 24);
    prefix += 4;
  } else {
    throw InputError(describe(path, "", "unsupported .npy version " + std::to_string(major)));
  }
  if (headerLen > kNpyMaxHeaderBytes) {
    throw InputError(describe(path, "header",
                              "declares " + std::to_string(headerLen) + " header bytes, more than the " +
                                  std::to_string(kNpyMaxHeaderBytes) + " accepted"));
  }
  if (size != UINT64_MAX && prefix + headerLen > size) {
    throw InputError(describe(path, "header",
                              "truncated header: declares " + std::to_string(headerLen) +
                                  " bytes, the file has " + std::to_string(size - std::min(size, prefix))));
  }
  std::string header(headerLen, '\0');
  readExact(in, header.data(), headerLen, path, "header");

  const auto fields = HeaderScanner(header, path).dict();
  auto field = [&](const std::string& key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end()) throw InputError(describe(path, key, "missing from the .npy header"));
    return it->second;
  };
  const std::string& descr = field("descr");
  if (descr != "'<f4'" && descr != "'=f4'") {
    throw InputError(
        describe(path, "descr", "dtype " + excerpt(descr) + " is not supported; use float32 ('<f4')"));
  }
  if (field("fortran_order") != "False") {
    throw InputError(
        describe(path, "fortran_order", "Fortran-ordered arrays are not supported; use C order"));
  }
  const std::string& shapeText = field("shape");
  if (shapeText.empty() || shapeText[0] != '(')
    throw InputError(describe(path, "shape", "expected a tuple, got " + excerpt(shapeText)));
  NpyArray arr;
  arr.shape = parseShape(shapeText, path);
  std::uint64_t count = 1;
  bool overflow = false;
  for (std::size_t d : arr.shape)
    overflow = overflow || __builtin_mul_overflow(count, std::uint64_t(d), &count);
  const std::uint64_t bytes = count * sizeof(float);
  if (overflow || count > std::numeric_limits<std::uint64_t>::max() / sizeof(float))
    throw InputError(describe(path, "shape", "the shape " + excerpt(shapeText) + " holds too many values"));
  // Refuse before allocating: the data must be in the file and fit in memory.
  if (size != UINT64_MAX && bytes > size - std::min(size, prefix + headerLen)) {
    throw InputError(describe(path, "",
                              "truncated data: the shape " + excerpt(shapeText) + " needs " +
                                  std::to_string(count) + " float32 values (" + formatBytes(double(bytes)) +
                                  "), the file holds " +
                                  formatBytes(double(size - std::min(size, prefix + headerLen)))));
  }
  if (bytes > memoryBudgetBytes()) {
    throw InputError(describe(path, "shape",
                              "the shape " + excerpt(shapeText) + " needs " + formatBytes(double(bytes)) +
                                  ", more than the memory budget of " +
                                  formatBytes(double(memoryBudgetBytes())) +
                                  " (half this machine's memory)"));
  }
  // Chunked, so that a stream of unknown size that ends early never had the whole array allocated.
  constexpr std::uint64_t kChunk = std::uint64_t(4) << 20;  // values
  for (std::uint64_t done = 0; done < count;) {
    const std::uint64_t n = std::min(kChunk, count - done);
    arr.data.resize(std::size_t(done + n));
    if (!in.read(reinterpret_cast<char*>(arr.data.data() + done), std::streamsize(n * sizeof(float)))) {
      throw InputError(
          describe(path, "", "truncated data: expected " + std::to_string(count) + " float32 values"));
    }
    done += n;
  }
  return arr;
}

NpyArray readNpy(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(describe(path, "", "is a directory"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(describe(path, "", "cannot open file"));
  std::uint64_t size = UINT64_MAX;
  if (std::filesystem::is_regular_file(path, ec)) {
    const auto s = std::filesystem::file_size(path, ec);
    if (!ec) size = s;
  }
  return readNpy(in, size, path);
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
  if (!out)
    throw OutputError(describe(path, "", "cannot create the file: " + std::string(std::strerror(errno))));
  const std::uint16_t len = static_cast<std::uint16_t>(header.size());
  const char lenBytes[2] = {char(len & 0xff), char(len >> 8)};
  out.write("\x93NUMPY\x01\x00", 8);
  out.write(lenBytes, 2);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(reinterpret_cast<const char*>(data), std::streamsize(count * sizeof(float)));
  out.close();
  if (!out) throw OutputError(describe(path, "", "write failed (disk full?)"));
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
