// NumPy .npy files holding float32 arrays in C order (version 1.0/2.0/3.0 headers, little-endian '<f4').
#pragma once

#include <cstddef>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "engine/uniform_grid.h"

namespace eddy {

struct NpyArray {
  std::vector<std::size_t> shape;  // outermost first, as NumPy prints it
  std::vector<float> data;         // C order
};

// Most dimensions a shape may have (NumPy's own limit).
inline constexpr std::size_t kNpyMaxDimensions = 32;
// Longest header accepted (NumPy writes under 100 bytes for a float32 array; it reads at most 10000).
inline constexpr std::uint32_t kNpyMaxHeaderBytes = 1u << 16;

// Throws InputError naming the file and what is wrong (not .npy, wrong dtype, Fortran order, a malformed
// header or shape, truncated). The declared data must be present in the file and fit the memory budget
// (engine/memory.h) before anything is allocated for it; data is read in bounded chunks.
NpyArray readNpy(const std::string& path);
// The same from a stream; `size` is the stream's length in bytes when known (else UINT64_MAX), `name` names
// it in errors.
NpyArray readNpy(std::istream& in, std::uint64_t size, const std::string& name);
// Throws OutputError naming the file when it cannot be created or fully written.
void writeNpy(const std::string& path, const std::vector<std::size_t>& shape, const float* data);

// A 3-D array of shape (nz, ny, nx) as a grid (x fastest) with the given spacing and origin, and back.
// readNpyGrid also accepts 1-D and 2-D arrays, as (1, 1, nx) and (1, ny, nx).
UniformGrid<float> readNpyGrid(const std::string& path, float spacing, glm::vec3 origin = glm::vec3(0.0f));
void writeNpyGrid(const std::string& path, const UniformGrid<float>& grid);

}  // namespace eddy
