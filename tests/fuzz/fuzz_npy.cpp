// Fuzz target: bytes as a .npy file, read with its length known (a file) and unknown (a pipe).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "engine/error.h"
#include "engine/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace eddy;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  for (const std::uint64_t length : {std::uint64_t(size), UINT64_MAX}) {
    std::istringstream in(bytes);
    try {
      const NpyArray a = readNpy(in, length, "fuzz.npy");
      std::size_t count = 1;
      for (std::size_t d : a.shape) count *= d;
      if (count != a.data.size()) __builtin_trap();  // the shape must describe the data read
    } catch (const InputError&) {
    }
  }
  return 0;
}
