// eddy sdf: the surface identifier and Eikonal solver on a given dense grid, timed.
//
// eddy sdf --density IN.npy --threshold T --out OUT.npy [--spacing H] [--max-distance D] [--strategy NAME]
//          [--threads N] [--repeat K] [--help]
// Reads float32 .npy of shape (nz, ny, nx) (x fastest), writes the SDF (world units, negative inside) the
// same way and prints one JSON line: medians identify_ms, fill_ms, total_ms over K runs, plus voxels,
// threads, strategy, has_surface, iterations, pinned. Bad input throws InputError naming the option or file
// and the range.
#pragma once

#include <string>
#include <vector>

namespace eddy {

// `args` excludes the program name and the word "sdf". Returns the exit code (0).
int runSdfCommand(const std::vector<std::string>& args);

}  // namespace eddy
