#include "apps/common/exports.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <span>
#include <tuple>
#include <vector>

#include "engine/error.h"
#include "engine/export/mesh.h"
#include "engine/export/mesh_io.h"
#include "engine/export/vdb_writer.h"
#include "engine/export/video_writer.h"
#include "engine/scene.h"
#include "sim/world.h"

namespace eddy {

namespace {

// The settings object of one kind: absent -> disabled, true -> defaults, an object -> its fields.
const nlohmann::json* kindObject(const nlohmann::json* value, const std::string& file,
                                 const std::string& field, bool& enabled) {
  enabled = false;
  if (!value) return nullptr;
  if (value->is_boolean()) {
    enabled = value->get<bool>();
    return nullptr;
  }
  if (!value->is_object())
    throw InputError(describe(file, field, "expected true, false or an object of settings"));
  enabled = true;
  return value;
}

std::string numbered(const std::string& folder, const char* stem, std::int64_t step, const char* extension) {
  char name[96];
  std::snprintf(name, sizeof name, "/%s_%05lld.%s", stem, static_cast<long long>(step), extension);
  return folder + name;
}

void makeFolder(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec || !std::filesystem::is_directory(path, ec)) {
    throw OutputError(describe(path, "", "cannot create the export folder: " + ec.message()));
  }
}

}  // namespace

std::vector<std::string> ExportSettings::kinds() const {
  std::vector<std::string> k;
  if (vdb) k.push_back("vdb");
  if (mesh) k.push_back("mesh");
  if (particles) k.push_back("particles");
  if (mp4) k.push_back("mp4");
  return k;
}

ExportSettings readExportSettings(const nlohmann::json& outputs, const std::string& file) {
  ExportSettings s;
  if (outputs.is_null() || outputs.empty()) return s;
  FieldReader r(outputs, file, "outputs");
  s.every = r.integer("every", 1, 10'000'000, 1);
  if (const auto* o = kindObject(r.raw("mesh"), file, "outputs.mesh", s.mesh)) {
    FieldReader m(*o, file, "outputs.mesh");
    if (const auto* formats = m.raw("formats")) {
      if (!formats->is_array() || formats->empty())
        throw InputError(
            describe(file, "outputs.mesh.formats", "expected a non-empty array of \"ply\", \"obj\""));
      s.meshPly = s.meshObj = false;
      for (const auto& f : *formats) {
        const std::string name = f.is_string() ? f.get<std::string>() : "";
        if (name == "ply") {
          s.meshPly = true;
        } else if (name == "obj") {
          s.meshObj = true;
        } else {
          throw InputError(describe(file, "outputs.mesh.formats", excerpt(f) + " is not \"ply\" or \"obj\""));
        }
      }
    }
    m.finish();
  }
  if (const auto* o = kindObject(r.raw("vdb"), file, "outputs.vdb", s.vdb)) {
    FieldReader v(*o, file, "outputs.vdb");
    s.vdbHalfWidth = float(v.number("half_width", 1.0, 64.0, 3.0, "cells"));
    s.vdbCompression = v.text("compression", {"blosc", "zip", "none"}, std::string("blosc"));
    v.finish();
  }
  if (const auto* o = kindObject(r.raw("particles"), file, "outputs.particles", s.particles)) {
    FieldReader p(*o, file, "outputs.particles");
    s.tracers = p.boolean("tracers", true);
    p.finish();
  }
  if (const auto* o = kindObject(r.raw("mp4"), file, "outputs.mp4", s.mp4)) {
    FieldReader v(*o, file, "outputs.mp4");
    s.fps = v.number("fps", 1.0, 240.0, 30.0, "frames/s");
    s.crf = v.integer("crf", 0, 51, 18);
    s.preset = v.text(
        "preset",
        {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"},
        std::string("veryfast"));
    v.finish();
  }
  r.finish();
  return s;
}

void selectExports(ExportSettings& s, const std::vector<std::string>& kinds) {
  auto has = [&](const char* k) { return std::find(kinds.begin(), kinds.end(), k) != kinds.end(); };
  s.vdb = has("vdb");
  s.mesh = has("mesh");
  s.particles = has("particles");
  s.mp4 = has("mp4");
}

Exporter::Exporter(std::string outDir, const ExportSettings& s, std::int64_t firstStep)
    : outDir_(std::move(outDir)), settings_(s), firstStep_(firstStep) {
  if (settings_.mesh) makeFolder(outDir_ + "/mesh");
  if (settings_.vdb) makeFolder(outDir_ + "/vdb");
  if (settings_.particles) makeFolder(outDir_ + "/particles");
  if (settings_.mp4) {
    if (!programOnPath("ffmpeg")) {  // said at once, not at the first frame
      throw InputError(describe("", "mp4",
                                "the mp4 export needs the ffmpeg program, which is not on PATH "
                                "(install it: apt-get install ffmpeg), or choose other exports"));
    }
    videoPath_ = outDir_ + "/video.mp4";
    std::error_code ec;
    if (firstStep_ > 0 && std::filesystem::exists(videoPath_, ec)) {
      // The run this one resumes recorded its frames up to the checkpoint (and perhaps past it).
      earlierVideo_ = outDir_ + "/video.before-resume.mp4";
      std::filesystem::rename(videoPath_, earlierVideo_, ec);
      if (ec)
        throw OutputError(describe(videoPath_, "", "cannot set the earlier video aside: " + ec.message()));
    }
  }
}

Exporter::~Exporter() = default;

void Exporter::add(Tally& t, const std::string& path) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  ++t.files;
  if (!ec) t.bytes += std::size_t(bytes);
}

ExportFrame exportFrame(const World& world, const Image* frame) {
  ExportFrame f;
  f.step = world.stats().step;
  f.time = world.stats().time;
  f.sdf = &world.sdf();
  f.density = &world.density();
  const FrameView view = world.frameView();
  f.temperature = view.temperature;
  f.smoke = view.smoke;
  f.flame = view.flame;
  f.sdfMaxDistance = world.frameView().sdfMaxDistance;
  f.vortons = &world.vortons();
  f.tracers = &world.tracers();
  f.frame = frame;
  return f;
}

void Exporter::exportStep(const ExportFrame& f, Profiler& profiler) {
  const std::int64_t step = f.step;
  if (!due(step)) return;
  if (settings_.mesh) {
    auto scope = profiler.scope("export mesh");
    extractIsosurface(*f.sdf, 0.0f, mesh_);
    if (settings_.meshPly) {
      const std::string path = numbered(outDir_ + "/mesh", "surface", step, "ply");
      writePly(path, mesh_);
      add(meshFiles_, path);
    }
    if (settings_.meshObj) {
      const std::string path = numbered(outDir_ + "/mesh", "surface", step, "obj");
      writeObj(path, mesh_);
      add(meshFiles_, path);
    }
  }
  if (settings_.vdb) {
    auto scope = profiler.scope("export vdb");
    const UniformGrid<float>& sdf = *f.sdf;
    const float maxDistance = f.sdfMaxDistance;
    float halfWidth = settings_.vdbHalfWidth * sdf.spacing();
    if (maxDistance > 0.0f) halfWidth = std::min(halfWidth, maxDistance);  // only unclamped distances
    VdbGrid surface;
    surface.name = "surface";
    surface.grid = &sdf;
    surface.kind = VdbGrid::Kind::LevelSet;
    surface.halfWidth = halfWidth;
    surface.unit = "m";
    surface.description = "signed distance to the liquid surface, negative inside";
    VdbGrid density;
    density.name = "density";
    density.grid = f.density;
    density.kind = VdbGrid::Kind::Fog;
    density.unit = "kg/m^3";
    density.description = "density excess over the ambient fluid";
    std::vector<VdbGrid> grids{surface, density};
    for (auto [g, name, unit, what] :
         {std::tuple{f.temperature, "temperature", "K", "temperature above the ambient"},
          std::tuple{f.smoke, "smoke", "kg/m^3", "soot concentration"},
          std::tuple{f.flame, "flame", "W/m^3", "heat release rate of combustion"}}) {
      if (!g) continue;
      VdbGrid v;
      v.name = name;
      v.grid = g;
      v.kind = VdbGrid::Kind::Fog;
      v.unit = unit;
      v.description = what;
      grids.push_back(v);
    }
    VdbWriteOptions options;
    options.step = step;
    options.time = f.time;
    options.compression = settings_.vdbCompression == "zip"    ? VdbCompression::Zip
                          : settings_.vdbCompression == "none" ? VdbCompression::None
                                                               : VdbCompression::Blosc;
    const std::string path = numbered(outDir_ + "/vdb", "fluid", step, "vdb");
    writeVdb(path, grids, options);
    add(vdb_, path);
  }
  if (settings_.particles && f.vortons) {
    auto scope = profiler.scope("export particles");
    const Vortons& v = *f.vortons;
    auto floats = [](const auto& values) {
      return std::span<const float>(reinterpret_cast<const float*>(values.data()),
                                    values.size() * (sizeof(values[0]) / sizeof(float)));
    };
    // The thermal scalars are doubles in the simulation; PLY points carry them as float32.
    auto narrowed = [](const std::vector<double>& values) {
      return std::vector<float>(values.begin(), values.end());
    };
    const std::vector<float> temperature = narrowed(v.temperature), fuel = narrowed(v.fuel),
                             smoke = narrowed(v.smoke);
    const PointColumn vortons[] = {{"position", 3, floats(v.position)},
                                   {"vorticity", 3, floats(v.vorticity)},
                                   {"density_excess", 1, floats(v.densityExcess)},
                                   {"radius", 1, floats(v.radius)},
                                   {"volume", 1, floats(v.volume)},
                                   {"temperature", 1, temperature},
                                   {"fuel", 1, fuel},
                                   {"smoke", 1, smoke},
                                   {"flame", 1, floats(v.flame)},
                                   {"age", 1, floats(v.age)}};
    std::string path = numbered(outDir_ + "/particles", "vortons", step, "ply");
    writePointsPly(path, v.size(), vortons);
    add(particles_, path);
    if (settings_.tracers && f.tracers) {
      const Tracers& t = *f.tracers;
      const PointColumn tracers[] = {
          {"position", 3, floats(t.position)}, {"age", 1, floats(t.age)}, {"density", 1, floats(t.density)}};
      path = numbered(outDir_ + "/particles", "tracers", step, "ply");
      writePointsPly(path, t.size(), tracers);
      add(particles_, path);
    }
  }
  if (settings_.mp4 && f.frame) {
    const Image* frame = f.frame;
    auto scope = profiler.scope("export mp4");
    if (!video_) {
      VideoSettings vs;
      vs.width = frame->width;
      vs.height = frame->height;
      vs.fps = settings_.fps;
      vs.crf = settings_.crf;
      vs.preset = settings_.preset;
      video_ = std::make_unique<VideoWriter>(
          earlierVideo_.empty() ? videoPath_ : outDir_ + "/video.resumed.mp4", vs);
    }
    video_->write(*frame);
  }
}

void Exporter::finish() {
  if (!video_) return;
  const std::size_t frames = video_->frames();
  video_->finish();
  video_.reset();
  if (!earlierVideo_.empty()) {
    // The earlier part holds the frames of the due steps up to and including the checkpoint's (0, every,
    // 2 every, ...); frames it recorded past the checkpoint are dropped, and the new ones follow.
    const std::int64_t kept = firstStep_ / settings_.every + 1;
    VideoSettings vs;
    vs.crf = settings_.crf;
    vs.preset = settings_.preset;
    joinVideos(earlierVideo_, std::size_t(kept), outDir_ + "/video.resumed.mp4", videoPath_, vs);
    std::error_code ec;
    std::filesystem::remove(earlierVideo_, ec);
    std::filesystem::remove(outDir_ + "/video.resumed.mp4", ec);
  }
  mp4_.files = 1;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(videoPath_, ec);
  mp4_.bytes = ec ? 0 : std::size_t(bytes);
  mp4Frames_ = frames;
}

nlohmann::json Exporter::summary() const {
  nlohmann::json j = nlohmann::json::object();
  auto put = [&](const char* name, bool on, const Tally& t) {
    if (on) j[name] = {{"files", t.files}, {"bytes", t.bytes}};
  };
  put("mesh", settings_.mesh, meshFiles_);
  put("vdb", settings_.vdb, vdb_);
  put("particles", settings_.particles, particles_);
  put("mp4", settings_.mp4, mp4_);
  if (settings_.mp4) j["mp4"]["frames"] = mp4Frames_;
  if (!j.empty()) j["every"] = settings_.every;
  return j;
}

}  // namespace eddy
