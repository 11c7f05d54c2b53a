// UniformGrid<T>: values at the points of a regular lattice with cubic cells.
//
// Point (i, j, k) sits at origin + spacing * (i, j, k); storage is x fastest, then y, then z
// (flat index i + nx * (j + ny * k)), which is NumPy's C order for an array of shape (nz, ny, nx).
// Sampling, splatting and the gradient use the same trilinear basis, so a splat followed by a sample is the
// transpose of a sample followed by a splat, and splatting conserves the sum of what is splatted.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/geometric.hpp>

namespace eddy {

struct GridShape {
  int nx = 0, ny = 0, nz = 0;
  std::size_t count() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
  bool operator==(const GridShape&) const = default;
};

// Geometry shared by every grid over the same lattice: shape, origin of point (0,0,0) and cell size.
struct GridGeometry {
  GridShape shape;
  glm::vec3 origin{0.0f};
  float spacing = 1.0f;

  std::size_t index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(shape.nx) * (std::size_t(j) + std::size_t(shape.ny) * std::size_t(k));
  }
  glm::vec3 position(int i, int j, int k) const {
    return origin + spacing * glm::vec3(float(i), float(j), float(k));
  }
  // Position of the far corner point (nx-1, ny-1, nz-1).
  glm::vec3 extentMax() const { return position(shape.nx - 1, shape.ny - 1, shape.nz - 1); }
  // Continuous lattice coordinates of a world point (point (i,j,k) maps to (i,j,k)).
  glm::vec3 toLattice(const glm::vec3& p) const { return (p - origin) / spacing; }
  bool operator==(const GridGeometry&) const = default;
};

template <typename T>
class UniformGrid {
 public:
  UniformGrid() = default;
  explicit UniformGrid(const GridGeometry& g, T fill = T{}) { reset(g, fill); }

  // Re-shapes the grid; storage is reused when the point count does not grow.
  void reset(const GridGeometry& g, T fill = T{}) {
    geometry_ = g;
    data_.assign(g.shape.count(), fill);
  }
  // Changes geometry without touching values (the caller overwrites them all).
  void reshape(const GridGeometry& g) {
    geometry_ = g;
    data_.resize(g.shape.count());
  }
  void fill(T v) { std::fill(data_.begin(), data_.end(), v); }

  const GridGeometry& geometry() const { return geometry_; }
  const GridShape& shape() const { return geometry_.shape; }
  int nx() const { return geometry_.shape.nx; }
  int ny() const { return geometry_.shape.ny; }
  int nz() const { return geometry_.shape.nz; }
  float spacing() const { return geometry_.spacing; }
  const glm::vec3& origin() const { return geometry_.origin; }
  std::size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }

  std::size_t index(int i, int j, int k) const { return geometry_.index(i, j, k); }
  glm::vec3 position(int i, int j, int k) const { return geometry_.position(i, j, k); }
  T& at(int i, int j, int k) { return data_[index(i, j, k)]; }
  const T& at(int i, int j, int k) const { return data_[index(i, j, k)]; }
  T& operator[](std::size_t n) { return data_[n]; }
  const T& operator[](std::size_t n) const { return data_[n]; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& values() { return data_; }
  const std::vector<T>& values() const { return data_; }

  // Trilinear interpolation; points outside the lattice are clamped to its boundary.
  T sample(const glm::vec3& p) const {
    int i0, j0, k0;
    float fx, fy, fz;
    locate(p, i0, j0, k0, fx, fy, fz);
    const int i1 = std::min(i0 + 1, nx() - 1), j1 = std::min(j0 + 1, ny() - 1),
              k1 = std::min(k0 + 1, nz() - 1);
    const T c00 = lerp(at(i0, j0, k0), at(i1, j0, k0), fx), c10 = lerp(at(i0, j1, k0), at(i1, j1, k0), fx);
    const T c01 = lerp(at(i0, j0, k1), at(i1, j0, k1), fx), c11 = lerp(at(i0, j1, k1), at(i1, j1, k1), fx);
    return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
  }

  // Adds `amount` to the 8 points around p with trilinear weights (which sum to 1, so the sum of all
  // values grows by exactly `amount`). A point outside the lattice deposits on the nearest boundary cell.
  void splat(const glm::vec3& p, T amount) {
    int i0, j0, k0;
    float fx, fy, fz;
    locate(p, i0, j0, k0, fx, fy, fz);
    const int i1 = std::min(i0 + 1, nx() - 1), j1 = std::min(j0 + 1, ny() - 1),
              k1 = std::min(k0 + 1, nz() - 1);
    const float gx = 1.0f - fx, gy = 1.0f - fy, gz = 1.0f - fz;
    at(i0, j0, k0) += amount * (gx * gy * gz);
    at(i1, j0, k0) += amount * (fx * gy * gz);
    at(i0, j1, k0) += amount * (gx * fy * gz);
    at(i1, j1, k0) += amount * (fx * fy * gz);
    at(i0, j0, k1) += amount * (gx * gy * fz);
    at(i1, j0, k1) += amount * (fx * gy * fz);
    at(i0, j1, k1) += amount * (gx * fy * fz);
    at(i1, j1, k1) += amount * (fx * fy * fz);
  }

  // Central-difference gradient at lattice point (i,j,k); one-sided on the boundary, zero along an axis
  // with a single point.
  glm::vec3 gradientAt(int i, int j, int k) const {
    return {diff(i, nx(), [&](int a) { return at(a, j, k); }),
            diff(j, ny(), [&](int a) { return at(i, a, k); }),
            diff(k, nz(), [&](int a) { return at(i, j, a); })};
  }
  // Gradient at an arbitrary point: trilinear interpolation of the lattice gradients.
  glm::vec3 gradient(const glm::vec3& p) const {
    int i0, j0, k0;
    float fx, fy, fz;
    locate(p, i0, j0, k0, fx, fy, fz);
    const int i1 = std::min(i0 + 1, nx() - 1), j1 = std::min(j0 + 1, ny() - 1),
              k1 = std::min(k0 + 1, nz() - 1);
    auto g = [&](int a, int b, int c) { return gradientAt(a, b, c); };
    const glm::vec3 c00 = glm::mix(g(i0, j0, k0), g(i1, j0, k0), fx),
                    c10 = glm::mix(g(i0, j1, k0), g(i1, j1, k0), fx);
    const glm::vec3 c01 = glm::mix(g(i0, j0, k1), g(i1, j0, k1), fx),
                    c11 = glm::mix(g(i0, j1, k1), g(i1, j1, k1), fx);
    return glm::mix(glm::mix(c00, c10, fy), glm::mix(c01, c11, fy), fz);
  }

 private:
  static T lerp(const T& a, const T& b, float t) { return a + (b - a) * t; }

  template <typename F>
  float diff(int a, int n, F&& v) const {
    if (n < 2) return 0.0f;
    const float h = spacing();
    if (a == 0) return float(v(1) - v(0)) / h;
    if (a == n - 1) return float(v(n - 1) - v(n - 2)) / h;
    return float(v(a + 1) - v(a - 1)) / (2.0f * h);
  }

  // Cell containing p (clamped) and the fractional position inside it.
  void locate(const glm::vec3& p, int& i, int& j, int& k, float& fx, float& fy, float& fz) const {
    const glm::vec3 q = geometry_.toLattice(p);
    axis(q.x, nx(), i, fx);
    axis(q.y, ny(), j, fy);
    axis(q.z, nz(), k, fz);
  }
  static void axis(float q, int n, int& i, float& f) {
    if (n < 2 || !(q > 0.0f)) {  // also catches NaN
      i = 0;
      f = 0.0f;
      return;
    }
    if (q >= float(n - 1)) {
      i = n - 2;
      f = 1.0f;
      return;
    }
    i = int(q);
    f = q - float(i);
  }

  GridGeometry geometry_;
  std::vector<T> data_;
};

}  // namespace eddy
