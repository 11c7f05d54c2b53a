#include "apps/eddy-demo/demo_ui.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

#include <glm/common.hpp>
#include <imgui.h>
#include <imgui_stdlib.h>

#include "engine/error.h"
#include "engine/image.h"
#include "engine/profiler.h"
#include "render/render_parameters.h"
#include "sim/world.h"

namespace eddy {
namespace {

constexpr std::size_t kPlotSamples = 600;   // steps kept for the plots
constexpr std::size_t kAverageSteps = 60;   // steps averaged in the profiler panel
constexpr float kRadiansPerPixel = 0.005f;  // orbit speed of a mouse drag

enum Key : int {
  kKeySpace = 32,
  kKeyC = 'C',
  kKeyF = 'F',
  kKeyG = 'G',
  kKeyH = 'H',
  kKeyO = 'O',
  kKeyP = 'P',
  kKeyR = 'R',
  kKeyS = 'S',
  kKeyT = 'T',
  kKeyV = 'V',
  kKeyEscape = 256,
};

double number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
}

double vectorLength(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) return 0.0;
  double s = 0.0;
  for (const auto& c : *it) s += c.get<double>() * c.get<double>();
  return std::sqrt(s);
}

bool pressed(int key) {
  return ImGui::IsKeyPressed(key, false);
}

}  // namespace

const std::vector<KeyBinding>& demoKeyMap() {
  static const std::vector<KeyBinding> map = {
      {kKeySpace, "Space", "play / pause"},
      {kKeyS, "S", "single step (pauses)"},
      {kKeyR, "R", "reset to the loaded state (keeps parameter edits)"},
      {kKeyH, "H", "hide / show the panels"},
      {kKeyV, "V", "next view: shaded, mask, normals, steps"},
      {kKeyF, "F", "refraction on / off"},
      {kKeyG, "G", "ground shadow on / off"},
      {kKeyO, "O", "vorton overlay on / off"},
      {kKeyT, "T", "tracer overlay on / off"},
      {kKeyP, "P", "screenshot (the picture alone) to the screenshot path"},
      {kKeyC, "C", "camera back to the scene's view"},
      {kKeyEscape, "Esc", "quit"},
  };
  return map;
}

DemoUi::DemoUi(SimulationThread& sim, std::string assetDir)
    : sim_(sim), assetDir_(std::move(assetDir)), renderParams_(renderParameters()) {
  World::declareParameters(shown_);
  render_ = renderBindings().read(renderParams_);
  series_ = {{"kinetic energy (J)", {}},
             {"|linear impulse| (m^4/s)", {}},
             {"max |omega| (1/s)", {}},
             {"vortons", {}},
             {"SDF time (ms)", {}}};
}

DemoUi::~DemoUi() {
  // Closing the app: what was recorded stays (the World and the simulation thread are not touched here).
  recording_ = false;
  if (pendingExport_) exportStep(*std::exchange(pendingExport_, nullptr), nullptr);
  finishExports();
}

std::vector<CaptureRequest> DemoUi::takeCaptures() {
  std::vector<CaptureRequest> out;
  out.swap(captures_);
  return out;
}

std::vector<std::string> DemoUi::sceneFiles() const {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(assetDir_ + "/scenes", ec))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

void DemoUi::takeSnapshot() {
  current_ = sim_.snapshot();
  const Snapshot& s = *current_;
  if (s.serial == lastSerial_) return;
  lastSerial_ = s.serial;

  if (s.sceneSerial != lastSceneSerial_) {
    lastSceneSerial_ = s.sceneSerial;
    try {
      selectedBody_ = -1;  // another scene, other bodies
      drag_.active = false;
      home_ = readCamera(s.scene.camera, s.scene.path);
      orbit_ = OrbitCamera(home_);
      moved_ = false;
      ParameterSet p = renderParameters();
      setRenderParameters(p, s.scene.render, s.scene.path);
      renderParams_ = p;
      render_ = renderBindings().read(renderParams_);
    } catch (const std::exception& e) {
      status_ = e.what();
    }
    sceneFiles_ = sceneFiles();
    const auto it = std::find(sceneFiles_.begin(), sceneFiles_.end(), s.scene.path);
    sceneIndex_ = it == sceneFiles_.end() ? -1 : int(it - sceneFiles_.begin());
  }
  // Refresh the UI's copy only once the simulation has applied every edit we sent; earlier snapshots
  // would briefly undo a drag in progress.
  if (s.commandsApplied == sim_.commandsQueued()) {
    for (const auto& [name, value] : s.parameters.items()) {
      if (!shown_.has(name)) continue;
      try {
        shown_.set(name, value, "demo");
      } catch (const InputError&) {
      }
    }
  }
  if (!s.frame || s.frame == lastFrame_) return;
  // The same step published again (its particles added for a recording): no new sample for the plots.
  const bool sameStep = lastFrame_ && s.loadSerial == lastLoadSerial_ && s.frame->step == lastFrame_->step;
  lastFrame_ = s.frame;
  if (sameStep) return;
  if (s.loadSerial != lastLoadSerial_) {
    lastLoadSerial_ = s.loadSerial;
    for (auto& series : series_) series.values.clear();
    stageHistory_.clear();
  }
  const nlohmann::json& st = s.frame->stats;
  const double values[] = {number(st, "kinetic_energy"), vectorLength(st, "linear_impulse"),
                           number(st, "max_vorticity"), number(st, "vortons"), number(st, "sdf_ms")};
  for (std::size_t i = 0; i < series_.size(); ++i) {
    series_[i].values.push_back(float(values[i]));
    if (series_[i].values.size() > kPlotSamples) series_[i].values.pop_front();
  }
  if (s.frame->stageNames != stageNames_) {
    stageNames_ = s.frame->stageNames;
    stageHistory_.clear();
  }
  stageHistory_.push_back(s.frame->stageMs);
  if (stageHistory_.size() > kAverageSteps) stageHistory_.pop_front();
}

void DemoUi::frame(int width, int height) {
  takeSnapshot();
  handleInput(width, height);
  updateRecording();
  if (!panelsVisible_) return;
  drawSimulationPanel();
  drawParametersPanel();
  drawRenderPanel();
  drawProfilerPanel();
  drawPlotsPanel();
  drawBodiesPanel();
  drawHelpPanel();
  drawBodyMarker(width, height);
}

void DemoUi::handleInput(int width, int height) {
  const ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureKeyboard) {
    // The recording steps the simulation itself (lockstep): play, step and reset are off until it stops.
    if (pressed(kKeySpace) || pressed(kKeyS) || pressed(kKeyR)) {
      if (recording_) {
        status_ = "recording: Stop it first to play, step or reset";
      } else if (pressed(kKeySpace)) {
        sim_.togglePlay();
      } else if (pressed(kKeyS)) {
        sim_.stepOnce();
      } else {
        sim_.reset();
      }
    }
    if (pressed(kKeyH)) panelsVisible_ = !panelsVisible_;
    if (pressed(kKeyV)) {
      const auto& views = renderParams_.spec("render.view").choices;
      const auto at = std::find(views.begin(), views.end(), renderParams_.choice("render.view"));
      setRenderParameter("render.view", views[std::size_t(at - views.begin() + 1) % views.size()]);
    }
    for (auto [key, name] :
         {std::pair{kKeyF, "render.refraction"}, std::pair{kKeyG, "render.ground_shadow"},
          std::pair{kKeyO, "render.show_vortons"}, std::pair{kKeyT, "render.show_tracers"}})
      if (pressed(key)) setRenderParameter(name, !renderParams_.flag(name));
    if (pressed(kKeyP)) screenshotNow(false);
    if (pressed(kKeyC)) {
      orbit_ = OrbitCamera(home_);
      moved_ = false;
    }
    if (pressed(kKeyEscape)) quit_ = true;
  }
  // Bodies first: a Ctrl + left drag that moves a body is not also an orbit.
  handleBodyMouse(width, height);
  if (!io.WantCaptureMouse) {
    // Drags move the scene with the mouse: the eye goes the opposite way. Ctrl + left belongs to the bodies.
    const ImVec2 d = io.MouseDelta;
    const bool moved = d.x != 0.0f || d.y != 0.0f;
    const float h = float(std::max(height, 1));
    const bool bodyGesture = drag_.active || io.KeyCtrl;
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f) && moved && !io.KeyShift && !bodyGesture) {
      orbit_.orbit(-d.x * kRadiansPerPixel, d.y * kRadiansPerPixel);
      moved_ = true;
    }
    if (moved && (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 0.0f) ||
                  ImGui::IsMouseDragging(ImGuiMouseButton_Middle, 0.0f) ||
                  (io.KeyShift && !bodyGesture && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)))) {
      orbit_.pan(-d.x / h, d.y / h);
      moved_ = true;
    }
    if (io.MouseWheel != 0.0f) {
      orbit_.dolly(std::pow(0.9f, io.MouseWheel));
      moved_ = true;
    }
  }
  (void)width;
}

void DemoUi::screenshotNow(bool withPanels) {
  std::string path = screenshotPath_;
  if (screenshotCount_ > 0) {
    // Later shots do not overwrite the first: name.png, name-1.png, name-2.png, ...
    const std::filesystem::path p(screenshotPath_);
    path = (p.parent_path() /
            (p.stem().string() + "-" + std::to_string(screenshotCount_) + p.extension().string()))
               .string();
  }
  ++screenshotCount_;
  requestScreenshot(path, withPanels);
  status_ = "screenshot: " + path;
}

namespace {

ExportFrame exportFrameOf(const SimulationFrame& f, const Image* picture) {
  ExportFrame e;
  e.step = f.step;
  e.time = f.time;
  e.sdf = &f.sdf;
  e.density = &f.density;
  e.temperature = f.temperature.empty() ? nullptr : &f.temperature;
  e.smoke = f.smoke.empty() ? nullptr : &f.smoke;
  e.flame = f.flame.empty() ? nullptr : &f.flame;
  e.sdfMaxDistance = f.sdfMaxDistance;
  if (f.hasParticles) {
    e.vortons = &f.vortons;
    e.tracers = &f.tracers;
  }
  e.frame = picture;
  return e;
}

std::string recordedKinds(const RecordSettings& s) {
  std::string k;
  for (auto [on, name] : {std::pair{s.png, "png"}, std::pair{s.mp4, "mp4"}, std::pair{s.mesh, "mesh"},
                          std::pair{s.vdb, "vdb"}, std::pair{s.particles, "particles"}})
    if (on) k += (k.empty() ? "" : ", ") + std::string(name);
  return k;
}

}  // namespace

void DemoUi::updateRecording() {
  // A recorded step whose picture did not come with the last frame is exported without its video frame.
  if (pendingExport_) exportStep(*std::exchange(pendingExport_, nullptr), nullptr);
  if (!recording_) {
    finishExports();  // stopped while the last picture was on its way
    return;
  }
  if (!current_->frame) return;
  if (sim_.errorCount() != recordErrors_) return failRecording("recording stopped: " + sim_.lastError());
  if (current_->loadSerial != recordLoadSerial_) {
    return failRecording("recording stopped: the scene was loaded or reset");
  }
  // Lockstep: record the frame at the target step, then ask for the next `every` steps. The capture happens
  // in this frame's render of exactly this snapshot, so no recorded step is skipped. A frame past the target
  // (a step already in flight when the recording started) is recorded as it comes.
  const bool caughtUp = current_->commandsApplied == sim_.commandsQueued() && !sim_.stepInFlight();
  if (!caughtUp || current_->frame->step < recordTarget_) return;
  recordTarget_ = current_->frame->step + active_.every;
  sim_.stepOnce(active_.every);  // the next steps run while this one is written (from its own snapshot)
  if (recordStep(current_->frame)) ++recordCount_;
}

bool DemoUi::recordStep(const std::shared_ptr<const SimulationFrame>& frame) {
  if (active_.png || active_.mp4) {
    CaptureRequest c;
    if (active_.png) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%05lld.png", static_cast<long long>(frame->step));
      c.path = active_.folder + name;
    }
    c.recording = true;
    captures_.push_back(std::move(c));
  }
  if (!exporter_) return true;
  if (active_.mp4) {
    pendingExport_ = frame;  // exported with its picture (writeCapture), at the latest by the next frame
    return true;
  }
  exportStep(*frame, nullptr);
  return recording_;
}

void DemoUi::exportStep(const SimulationFrame& frame, const Image* picture) {
  if (!exporter_) return;
  try {
    Profiler profiler;  // the UI's own: the World's profiler belongs to the simulation thread
    profiler.beginFrame();
    exporter_->exportStep(exportFrameOf(frame, picture), profiler);
    exportNames_ = profiler.stageNames();
    exportMs_ = profiler.currentFrame();
    exportStep_ = frame.step;
  } catch (const std::exception& e) {
    failRecording("recording stopped at step " + std::to_string(frame.step) + ": " + e.what());
  }
}

void DemoUi::writeCapture(const CaptureRequest& c, const Image& picture) {
  if (!c.path.empty()) {
    try {
      writePng(c.path, picture);
    } catch (const std::exception& e) {
      if (c.recording && recording_) return failRecording(std::string("recording stopped: ") + e.what());
      status_ = std::string("screenshot failed: ") + e.what();
    }
  }
  if (!c.recording || c.withPanels || !pendingExport_) return;
  exportStep(*std::exchange(pendingExport_, nullptr), &picture);
  if (!recording_) finishExports();
}

void DemoUi::finishExports() {
  if (!exporter_) return;
  std::unique_ptr<Exporter> exporter = std::move(exporter_);
  try {
    exporter->finish();
    if (active_.mp4) {
      const nlohmann::json summary = exporter->summary();
      const auto frames = summary["mp4"].value("frames", std::size_t(0));
      status_ += " (video.mp4: " + std::to_string(frames) + " frames)";
    }
  } catch (const std::exception& e) {
    status_ = std::string("recording: the video could not be finished: ") + e.what();
  }
}

void DemoUi::failRecording(const std::string& message) {
  const bool wasRecording = recording_ || exporter_;
  stopRecording();
  pendingExport_.reset();
  finishExports();
  if (wasRecording) status_ = message;  // the first error, not what finishing then said
}

void DemoUi::stopRecording() {
  if (recording_) {
    recording_ = false;
    if (active_.particles) sim_.setFullParticles(false);
    status_ = "recorded " + std::to_string(recordCount_) + " steps to " + active_.folder + " (" +
              recordedKinds(active_) + ")";
  }
  if (!pendingExport_) finishExports();  // else once its picture was written, or by the next frame
}

bool DemoUi::startRecording(const std::string& folder, int everySteps) {
  RecordSettings s;
  s.folder = folder;
  s.every = everySteps;
  return startRecording(s);
}

bool DemoUi::startRecording(const RecordSettings& settings) {
  if (recording_ || exporter_) {
    status_ = "record: already recording";
    return false;
  }
  if (!current_ || !current_->frame) {
    status_ = "record: no scene loaded";
    return false;
  }
  if (!settings.any()) {
    status_ = "record: choose at least one of png, mp4, mesh, vdb, particles";
    return false;
  }
  RecordSettings s = settings;
  s.every = std::clamp(s.every, 1, 100000);
  if (s.folder.empty()) s.folder = ".";
  std::error_code ec;
  std::filesystem::create_directories(s.folder, ec);
  if (ec || !std::filesystem::is_directory(s.folder, ec)) {
    status_ = "record: cannot create the folder " + s.folder + (ec ? ": " + ec.message() : "");
    return false;
  }
  ExportSettings e;
  e.mp4 = s.mp4;
  e.mesh = s.mesh;
  e.vdb = s.vdb;
  e.particles = s.particles;
  e.every = 1;  // the lockstep visits exactly the recorded steps
  try {
    if (e.any()) exporter_ = std::make_unique<Exporter>(s.folder, e);
  } catch (const std::exception& ex) {
    exporter_.reset();
    status_ = std::string("record: ") + ex.what();
    return false;
  }
  active_ = s;
  sim_.pause();
  if (s.particles) sim_.setFullParticles(true);  // applied before the first recorded step is taken
  recording_ = true;
  recordCount_ = 0;
  recordTarget_ = current_->frame->step;
  recordLoadSerial_ = current_->loadSerial;
  recordErrors_ = sim_.errorCount();
  exportNames_.clear();
  exportMs_.clear();
  exportStep_ = -1;
  status_ = "recording " + recordedKinds(s) + " to " + s.folder;
  return true;
}

bool DemoUi::saveScene(const std::string& path, bool currentCamera) {
  if (!current_ || !current_->frame) {
    status_ = "save: no scene loaded";
    return false;
  }
  SceneFile scene = current_->scene;
  scene.parameters = current_->parameters;  // every declared value, so defaults changing later cannot drift
  scene.render = renderObject(renderParams_);  // and every render value, the panel's edits included
  if (currentCamera) scene.camera = toJson(camera());
  try {
    const std::filesystem::path p(path);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    std::ofstream out(path);
    out << toJson(scene).dump(2) << '\n';
    if (!out) throw std::runtime_error("cannot write " + path);
  } catch (const std::exception& e) {
    status_ = std::string("save failed: ") + e.what();
    return false;
  }
  status_ = "saved " + path + " (reproduce: eddy run " + path + ")";
  return true;
}

void DemoUi::drawSimulationPanel() {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, 0), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Simulation")) {
    ImGui::End();
    return;
  }
  const std::vector<std::string>& files = sceneFiles_;
  const std::string preview = sceneIndex_ >= 0 && sceneIndex_ < int(files.size())
                                  ? std::filesystem::path(files[std::size_t(sceneIndex_)]).stem().string()
                                  : (current_->scene.path.empty() ? "(none)" : current_->scene.path);
  if (ImGui::BeginCombo("scene", preview.c_str())) {
    if (ImGui::IsWindowAppearing()) sceneFiles_ = sceneFiles();  // re-list the folder each time it opens
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (ImGui::Selectable(std::filesystem::path(files[i]).stem().string().c_str(), int(i) == sceneIndex_)) {
        sceneIndex_ = int(i);
        stopRecording();  // another scene: what was recorded is finished first
        sim_.loadFile(files[i]);
      }
    }
    ImGui::EndCombo();
  }
  ImGui::InputText("##open", &openPath_);
  ImGui::SameLine();
  if (ImGui::Button("Open") && !openPath_.empty()) {
    stopRecording();
    sim_.loadFile(openPath_);
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Load the scene file typed at the left");

  const bool playing = sim_.playing();
  ImGui::BeginDisabled(recording_);  // the recording steps the simulation itself
  if (ImGui::Button(playing ? "Pause" : "Play")) sim_.togglePlay();
  ImGui::SameLine();
  if (ImGui::Button("Step")) sim_.stepOnce();
  ImGui::SameLine();
  if (ImGui::Button("Reset")) sim_.reset();
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (sim_.stepInFlight()) {
    ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.2f, 1.0f), "stepping...");
  } else {
    ImGui::TextDisabled(playing ? "playing" : "idle");
  }

  // dt comes from its declaration like every parameter; only its placement here is special.
  ParameterEdit edit;
  if (drawParameterWidget(shown_, shown_.spec("time.dt"), edit)) sim_.setParameter(edit.name, edit.value);
  if (ImGui::DragFloat("speed", &speed_, 0.01f, 0.0f, 100.0f, speed_ == 0.0f ? "max" : "%.2fx",
                       ImGuiSliderFlags_AlwaysClamp))
    sim_.setSpeed(speed_);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Simulated seconds per wall-clock second while playing; 0 = as fast as steps go");

  if (const auto& f = current_->frame) {
    ImGui::Text("step %lld   t = %.4f s   dt = %.3g s", static_cast<long long>(f->step), f->time,
                number(f->stats, "dt"));
    ImGui::Text("%zu vortons, %zu tracers, grid %dx%dx%d%s", f->vortonPositions.size(),
                f->tracerPositions.size(), f->sdf.shape().nx, f->sdf.shape().ny, f->sdf.shape().nz,
                f->hasSurface ? "" : ", no surface");
    ImGui::Text("last step %.1f ms", f->wallMs);
  } else {
    ImGui::TextDisabled("no scene loaded");
  }
  const std::string error = sim_.lastError();
  if (!error.empty()) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(ImVec4(1.0f, 0.4f, 0.4f, 1.0f), "%s", error.c_str());
    ImGui::PopTextWrapPos();
    if (ImGui::SmallButton("dismiss")) sim_.clearError();
  }

  if (ImGui::CollapsingHeader("Save, screenshot, record")) {
    ImGui::InputText("scene file", &savePath_);
    ImGui::Checkbox("current view as camera", &saveCurrentCamera_);
    ImGui::SameLine();
    if (ImGui::Button("Save scene")) saveScene(savePath_, saveCurrentCamera_);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "The loaded scene with every current parameter value; `eddy run FILE` reproduces a run\n"
          "from step 0 with these values (seed 1), as Reset then Play does here.");
    ImGui::InputText("screenshot", &screenshotPath_);
    ImGui::Checkbox("with panels", &screenshotPanels_);
    ImGui::SameLine();
    if (ImGui::Button("Screenshot")) screenshotNow(screenshotPanels_);
    ImGui::BeginDisabled(recording_ || exporter_ != nullptr);
    ImGui::InputText("record folder", &record_.folder);
    ImGui::InputInt("every N steps", &record_.every);
    record_.every = std::clamp(record_.every, 1, 100000);
    const struct {
      bool* on;
      const char* label;
      const char* tip;
    } kinds[] = {
        {&record_.png, "png", "frame_NNNNN.png: the picture without panels (NNNNN = step)"},
        {&record_.mp4, "mp4", "video.mp4: the same pictures as H.264 video (needs the ffmpeg program)"},
        {&record_.mesh, "mesh", "mesh/surface_NNNNN.ply: the liquid surface as a closed triangle mesh"},
        {&record_.vdb, "vdb",
         "vdb/fluid_NNNNN.vdb: OpenVDB surface level set, density fog (and temperature, smoke, flame)"},
        {&record_.particles, "particles",
         "particles/vortons_NNNNN.ply and tracers_NNNNN.ply: every particle field as PLY points"},
    };
    for (std::size_t i = 0; i < std::size(kinds); ++i) {
      if (i > 0) ImGui::SameLine();
      ImGui::Checkbox(kinds[i].label, kinds[i].on);
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", kinds[i].tip);
    }
    ImGui::EndDisabled();
    if (!recording_) {
      ImGui::BeginDisabled(exporter_ != nullptr);  // a stopped recording's last picture still to come
      if (ImGui::Button("Record")) startRecording(record_);
      ImGui::EndDisabled();
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "Pauses playback and records every N-th step from this one into the folder, in lockstep with\n"
            "the simulation: no recorded step is skipped. Play, Step and Reset are off until Stop.");
    } else {
      if (ImGui::Button("Stop")) stopRecording();
      ImGui::SameLine();
      ImGui::Text("%d steps recorded", recordCount_);
    }
  }
  if (!status_.empty()) ImGui::TextWrapped("%s", status_.c_str());
  ImGui::End();
}

void DemoUi::drawParametersPanel() {
  ImGui::SetNextWindowPos(ImVec2(10, 290), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, std::max(160.0f, ImGui::GetIO().DisplaySize.y - 300)),
                           ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Parameters")) {
    parameterPanel_ = {};
    ImGui::End();
    return;
  }
  ImGui::InputTextWithHint("##filter", "filter by name", &parameterFilter_);
  // A liquid scene's own parameters come first; the gas groups below them do not act on it.
  const bool liquid = shown_.choice("liquid.model") == "flip";
  parameterPanel_ = drawParameterPanel(shown_, parameterFilter_, liquid ? "liquid" : "");
  for (const ParameterEdit& e : parameterPanel_.edits) sim_.setParameter(e.name, e.value);
  ImGui::End();
}

void DemoUi::setRenderParameter(const std::string& name, const nlohmann::json& value) {
  renderParams_.set(name, value, "demo");
  render_ = renderBindings().read(renderParams_);
}

// Generated from the render.* declarations, like the Parameters panel.
void DemoUi::drawRenderPanel() {
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x - 370, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, 270), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Render")) {
    renderPanel_ = {};
    ImGui::End();
    return;
  }
  if (overlayInfo_.slice)
    ImGui::TextDisabled("slice: %.3g .. %.3g at %.3g", overlayInfo_.sliceMin, overlayInfo_.sliceMax,
                        overlayInfo_.slicePlane);
  renderPanel_ = drawParameterPanel(renderParams_);
  if (!renderPanel_.edits.empty()) render_ = renderBindings().read(renderParams_);
  ImGui::End();
}

void DemoUi::drawProfilerPanel() {
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x - 370, 290), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, 230), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Profiler")) {
    ImGui::End();
    return;
  }
  const auto& f = current_->frame;
  if (!f) {
    ImGui::TextDisabled("no step yet");
    ImGui::End();
    return;
  }
  std::vector<double> mean(stageNames_.size(), 0.0);
  for (const auto& row : stageHistory_)
    for (std::size_t i = 0; i < mean.size() && i < row.size(); ++i)
      mean[i] += row[i] / double(stageHistory_.size());
  double scale = 1e-6;
  for (std::size_t i = 0; i < mean.size(); ++i) scale = std::max({scale, mean[i], f->stageMs[i]});
  for (double ms : exportMs_) scale = std::max(scale, ms);
  ImGui::Text("step %lld: %.1f ms wall; render submit %.1f ms; UI %.0f fps", static_cast<long long>(f->step),
              f->wallMs, renderMs_, ImGui::GetIO().Framerate);
  ImGui::TextDisabled("bar: this step; text: this step / mean of last %zu", stageHistory_.size());
  if (ImGui::BeginTable("stages", 2, ImGuiTableFlags_SizingStretchProp)) {
    for (std::size_t i = 0; i < stageNames_.size(); ++i) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(stageNames_[i].c_str());
      ImGui::TableNextColumn();
      char text[64];
      std::snprintf(text, sizeof text, "%.2f / %.2f ms", f->stageMs[i], mean[i]);
      ImGui::ProgressBar(float(f->stageMs[i] / scale), ImVec2(-1.0f, 0.0f), text);
    }
    // The recording's exports run on the UI thread: the last recorded step's, in the same scale.
    for (std::size_t i = 0; i < exportNames_.size() && i < exportMs_.size(); ++i) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextDisabled("%s", exportNames_[i].c_str());
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip("the recording's export of step %lld (UI thread)",
                          static_cast<long long>(exportStep_));
      ImGui::TableNextColumn();
      char text[64];
      std::snprintf(text, sizeof text, "%.2f ms (step %lld)", exportMs_[i],
                    static_cast<long long>(exportStep_));
      ImGui::ProgressBar(float(exportMs_[i] / scale), ImVec2(-1.0f, 0.0f), text);
    }
    ImGui::EndTable();
  }
  ImGui::End();
}

void DemoUi::drawPlotsPanel() {
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x - 370, 530), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, std::max(120.0f, ImGui::GetIO().DisplaySize.y - 540)),
                           ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Plots")) {
    ImGui::End();
    return;
  }
  for (const Series& s : series_) {
    std::vector<float> v(s.values.begin(), s.values.end());
    char overlay[64];
    std::snprintf(overlay, sizeof overlay, "%.4g", v.empty() ? 0.0 : double(v.back()));
    ImGui::TextUnformatted(s.label);
    // The width in pixels: ImGui 1.86's PlotLines reads only 0 as "item width", and a negative width (the
    // "fill" of other widgets) as a frame of negative size, drawn as a sliver.
    const float width = std::max(ImGui::GetContentRegionAvail().x, 40.0f);
    ImGui::PlotLines((std::string("##") + s.label).c_str(), v.data(), int(v.size()), 0, overlay, FLT_MAX,
                     FLT_MAX, ImVec2(width, 36.0f));
  }
  ImGui::End();
}

void DemoUi::drawHelpPanel() {
  ImGui::SetNextWindowPos(ImVec2(380, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(380, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowCollapsed(true, ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Help")) {
    ImGui::End();
    return;
  }
  ImGui::TextUnformatted("Keys (when no text field has focus):");
  for (const KeyBinding& k : demoKeyMap()) ImGui::BulletText("%-6s %s", k.name, k.action);
  ImGui::TextUnformatted("Mouse over the picture:");
  ImGui::BulletText("left drag: orbit around the target");
  ImGui::BulletText("right or middle drag, Shift+left drag: pan");
  ImGui::BulletText("wheel: dolly in / out");
  ImGui::BulletText("left click on a body: select it (Bodies panel)");
  ImGui::BulletText("Ctrl+left drag: move the body under the mouse (else the selected one)");
  ImGui::TextUnformatted("    facing the camera; let go, a dynamic body rests, others keep their velocity");
  ImGui::End();
}

}  // namespace eddy
