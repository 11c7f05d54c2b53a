// Checkpoints of `eddy run`: the whole state of a run between two steps, written every --checkpoint-every
// steps and when the run is interrupted, and read back by --resume.
//
// A checkpoint is an archive (engine/archive.h: magic EDDYCKPT, format version, FNV-1a checksum) whose
// payload holds a "run" section (a JSON record of what the run was asked to do: the scene itself, its
// --set overrides, seed, frame size, budgets, --frames-every, the exports, the requested steps and the
// output folder) followed by the World's own sections (World::writeState). A resumed run rebuilds the same
// World from the record and reads the state over it, so its stats.jsonl lines and frames are those the
// uninterrupted run would have written (the per-stage timings excepted).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "apps/common/scene_options.h"
#include "apps/common/exports.h"
#include "engine/archive.h"
#include "engine/scene.h"

namespace eddy {

class World;

inline constexpr ArchiveKind kCheckpointKind{{'E', 'D', 'D', 'Y', 'C', 'K', 'P', 'T'}, 3, "checkpoint"};

struct RunRecord {
  SceneFile scene;
  SceneOptions options;  // sets, seed, width, height, budget (threads are not part of the result)
  long long framesEvery = 1, steps = 0;
  ExportSettings exports;
  std::string outDir;
};

// Writes `world`'s state at its current step with `record`, atomically; throws OutputError naming the file.
void writeRunCheckpoint(const std::string& path, const RunRecord& record, const World& world);

// A checkpoint read and checked, its record parsed; the World's sections follow in `payload`.
struct RunCheckpoint {
  std::string path;
  RunRecord record;
  std::vector<std::uint8_t> payload;
  std::size_t worldOffset = 0;  // where the World's sections start in payload
};
// Throws InputError naming the file when it is missing, not a checkpoint, of another format version,
// truncated, corrupt, or holds a record this build cannot use.
RunCheckpoint readRunCheckpoint(const std::string& path);
// Reads the World's sections over `world` (loaded from the record's scene, options and seed).
void restoreWorld(const RunCheckpoint& checkpoint, World& world);

}  // namespace eddy
