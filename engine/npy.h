// NumPy .npy files holding float32 arrays in C order (version 1.0/2.0/3.0 headers, little-endian '<f4').
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "engine/uniform_grid.h"

namespace eddy {

struct NpyArray {
  std::vector<std::size_t> shape;  // outermost first, as NumPy prints it
  std::vector<float> data;         // C order
};

// Throws InputError naming the file and what is wrong (not .npy, wrong dtype, Fortran order, truncated).
NpyArray readNpy(const std::string& path);
void writeNpy(const std::string& path, const std::vector<std::size_t>& shape, const float* data);

// A 3-D array of shape (nz, ny, nx) as a grid (x fastest) with the given spacing and origin, and back.
// readNpyGrid also accepts 1-D and 2-D arrays, as (1, 1, nx) and (1, ny, nx).
UniformGrid<float> readNpyGrid(const std::string& path, float spacing, glm::vec3 origin = glm::vec3(0.0f));
void writeNpyGrid(const std::string& path, const UniformGrid<float>& grid);

}  // namespace eddy
