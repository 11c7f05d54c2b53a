// The exports of `eddy run`: files other tools open, written as the run goes.
//
//   mesh       mesh/surface_NNNNN.ply (and .obj when asked: "formats": ["ply", "obj"]): the liquid surface
//              (the SDF's zero set) as a closed triangle mesh, normals from the SDF's gradient
//              (engine/export/mesh.h). PLY is the default: binary, a fifth of OBJ's size and several times
//              faster to write (docs/benchmarks.md).
//   vdb        vdb/fluid_NNNNN.vdb: a "surface" level set (narrow band) and a "density" fog grid
//              (engine/export/vdb_writer.h)
//   particles  particles/vortons_NNNNN.ply (position, vorticity, density_excess, radius, volume,
//              temperature, fuel, smoke, flame, age) and particles/tracers_NNNNN.ply (position, age,
//              density)
//   mp4        video.mp4: the rendered frames, H.264 through the ffmpeg program
//   (engine/export/video_writer.h)
//
// Chosen in the scene's "outputs" object or by `eddy run --export LIST`; each runs every `every` steps
// (step 0 included). Every file is written atomically (a temporary file renamed over the target), so a
// killed run leaves whole files only. The scene's "outputs" object:
//   {"every": K, "mesh": {"formats": ["ply"]}, "vdb": {"half_width": cells, "compression": "blosc"},
//    "particles": {"tracers": true}, "mp4": {"fps": 30, "crf": 18, "preset": "veryfast"}}
// where a kind is enabled by its key (an object of settings, or true).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/export/mesh.h"
#include "engine/image.h"
#include "engine/profiler.h"
#include "engine/uniform_grid.h"

namespace eddy {

class World;
class VideoWriter;
struct Vortons;
struct Tracers;

// What one step offers the exports: views valid for the call.
struct ExportFrame {
  std::int64_t step = 0;
  double time = 0.0;
  const UniformGrid<float>* sdf = nullptr;      // the liquid's signed distance field (mesh, vdb)
  const UniformGrid<float>* density = nullptr;  // the splatted density excess (vdb)
  // The volume fields (vdb: fog grids temperature, smoke, flame); null when the scene carries none.
  const UniformGrid<float>*temperature = nullptr, *smoke = nullptr, *flame = nullptr;
  float sdfMaxDistance = 0.0f;       // the SDF's clamp, 0 = unbounded
  const Vortons* vortons = nullptr;  // particles; null: the particles export writes none
  const Tracers* tracers = nullptr;
  const Image* frame = nullptr;  // the step's rendered picture (mp4); null: no video frame this step
};
ExportFrame exportFrame(const World& world, const Image* frame);

struct ExportSettings {
  bool mesh = false, vdb = false, particles = false, mp4 = false;
  long long every = 1;
  bool meshPly = true, meshObj = false;
  float vdbHalfWidth = 3.0f;             // cells
  std::string vdbCompression = "blosc";  // blosc | zip | none (the active mask is always on)
  bool tracers = true;                   // particles: also the tracers
  double fps = 30.0;
  int crf = 18;
  std::string preset = "veryfast";
  bool any() const { return mesh || vdb || particles || mp4; }
  std::vector<std::string> kinds() const;
};

// Reads a scene's "outputs" object; throws InputError naming the file and "outputs.<field>".
ExportSettings readExportSettings(const nlohmann::json& outputs, const std::string& file);
// Enables exactly `kinds` (from --export), keeping the scene's settings for each.
void selectExports(ExportSettings& s, const std::vector<std::string>& kinds);

class Exporter {
 public:
  // Creates the folders under `outDir`; the video starts at the first frame. `firstStep` > 0 resumes a run:
  // the video then continues the one already in outDir (video.mp4 is joined with the new frames at finish).
  Exporter(std::string outDir, const ExportSettings& s, std::int64_t firstStep = 0);
  ~Exporter();
  Exporter(const Exporter&) = delete;
  Exporter& operator=(const Exporter&) = delete;

  // Whether step `step` exports anything, and whether it needs a rendered frame (mp4).
  bool due(std::int64_t step) const { return settings_.any() && step % settings_.every == 0; }
  bool wantsFrame(std::int64_t step) const { return settings_.mp4 && due(step); }
  // Writes what is due at the frame's step.
  void exportStep(const ExportFrame& frame, Profiler& profiler);
  // Closes the video (waits for ffmpeg). Call also on an interrupted run: what was recorded stays playable.
  void finish();
  // Files and bytes written per kind (summary.json's "exports").
  nlohmann::json summary() const;

 private:
  struct Tally {
    std::size_t files = 0, bytes = 0;
  };
  void add(Tally& t, const std::string& path);
  std::string outDir_;
  ExportSettings settings_;
  std::int64_t firstStep_ = 0;
  std::unique_ptr<VideoWriter> video_;
  std::string videoPath_, earlierVideo_;
  Tally meshFiles_, vdb_, particles_, mp4_;
  TriangleMesh mesh_;  // reused from export to export
  std::size_t mp4Frames_ = 0;
};

}  // namespace eddy
