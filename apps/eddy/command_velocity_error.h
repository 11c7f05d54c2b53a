// eddy velocity-error: how far a velocity solver is from the direct sum on a scene's vortons, and how fast.
//
// eddy velocity-error SCENE.json [--solver NAME] [--theta T] [--core NAME] [--leaf-size N] [--sample N]
//                    [--threads T] [--help]
// Loads the scene (World::load), evaluates the chosen solver (default treecode) at all vortons with gradient,
// and the direct sum at a deterministic subsample of them (every k-th vorton, about N of them; default 2000),
// and prints one JSON line: solver, core, theta, vortons, sample, velocity_rms (relative RMS error of u),
// velocity_max (largest |du| / RMS |u|), gradient_rms (relative RMS error of grad u), solver_ms (all
// vortons), direct_ms (the subsample), direct_ms_all (estimated for all vortons, scaled by vortons / sample),
// threads. Bad input throws InputError naming the option or file and the allowed range.
#pragma once

#include <string>
#include <vector>

namespace eddy {

// `args` excludes the program name and the word "velocity-error". Returns the exit code (0).
int runVelocityErrorCommand(const std::vector<std::string>& args);

}  // namespace eddy
