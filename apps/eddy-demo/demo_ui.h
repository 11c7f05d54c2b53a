// DemoUi: every panel of eddy-demo, GL-free apart from ImGui's own calls, so the same code runs in the GLFW
// window and in an OSMesa test. Each frame it takes the simulation thread's latest snapshot, handles keys and
// mouse that ImGui does not claim, draws the panels and turns the user's actions into queued simulation
// commands. It never touches the World and never waits for a step.
//
// Panels: Simulation (scene picker over <assets>/scenes plus open-file, play/pause/step/reset, dt and speed,
// step-in-flight indicator, save scene, screenshot, record: PNG sequence, mp4, mesh, vdb, particles),
// Parameters (generated from the declared ParameterSet), Render (view, optics, environment, debug views and
// overlays), Profiler (per-stage ms this step and averaged, as bars), Plots (energy, impulse, max |omega|,
// vortons, SDF time over steps), Bodies (the scene's solid bodies, live, the selected one's position and
// velocity editable), Help (key map and mouse).
// Bodies in the view: a left click selects the body under the mouse (nothing: none); Ctrl + left drag moves
// the body under the mouse (else the selected one) in the plane through its centre facing the camera, with
// the drag's velocity (body_picking.h); on release a dynamic body is left at rest, a static or kinematic one
// gets back the velocity it had. Every change goes through SimulationThread::placeBody, between steps.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "apps/common/exports.h"
#include "apps/eddy-demo/body_picking.h"
#include "apps/eddy-demo/parameter_panel.h"
#include "apps/eddy-demo/simulation_thread.h"
#include "engine/parameters.h"
#include "render/orbit_camera.h"
#include "render/overlays.h"
#include "render/render_settings.h"

namespace eddy {

// A frame the renderer should capture after drawing the current frame: the picture alone, or the window with
// its panels. The renderer hands the read-back picture to DemoUi::writeCapture, which writes the PNG and
// feeds a recording's exports.
struct CaptureRequest {
  std::string path;  // the PNG to write; empty: none (a recording's mp4 frame without the PNG sequence)
  bool withPanels = false;
  bool recording = false;  // the picture of a recorded step (the recording's PNG and its mp4 frame)
};

// What the Record section records: the picture as a PNG sequence and the exports of `eddy run` (written by an
// Exporter into `folder`, see apps/common/exports.h), every `every`-th step starting with the current one.
struct RecordSettings {
  std::string folder = "eddy-frames";
  int every = 1;
  bool png = true;         // folder/frame_NNNNN.png (NNNNN = step)
  bool mp4 = false;        // folder/video.mp4: the recorded pictures, H.264 through ffmpeg
  bool mesh = false;       // folder/mesh/surface_NNNNN.ply (the mesh export's default format)
  bool vdb = false;        // folder/vdb/fluid_NNNNN.vdb
  bool particles = false;  // folder/particles/vortons_NNNNN.ply and tracers_NNNNN.ply
  bool any() const { return png || mp4 || mesh || vdb || particles; }
};

// One row of the key map; `key` is the index ImGui's GLFW backend uses (GLFW key codes: letters are their
// upper-case ASCII code, space is 32, Escape 256, F1 290).
struct KeyBinding {
  int key;
  const char* name;
  const char* action;
};
const std::vector<KeyBinding>& demoKeyMap();

class DemoUi {
 public:
  DemoUi(SimulationThread& sim, std::string assetDir);
  ~DemoUi();  // finishes a recording in progress (its video is finalized)
  DemoUi(const DemoUi&) = delete;
  DemoUi& operator=(const DemoUi&) = delete;

  // Call between ImGui::NewFrame and ImGui::Render; width/height: the framebuffer the picture fills.
  void frame(int width, int height);

  // What to draw this frame (the snapshot frame() took): null before the first scene loaded.
  const std::shared_ptr<const Snapshot>& current() const { return current_; }
  // The scene's camera until the mouse first moves it, then the orbit camera's.
  Camera camera() const { return moved_ ? orbit_.camera() : home_; }
  // The render.* group as the Render panel edits it, and the RenderSettings read from it.
  const RenderSettings& renderSettings() const { return render_; }
  const ParameterSet& shownRenderParameters() const { return renderParams_; }
  // Sets one render.* value (validated against its declaration, InputError otherwise), as the panel does.
  void setRenderParameter(const std::string& name, const nlohmann::json& value);
  // The Render panel as drawn this frame (for tests).
  const ParameterPanelResult& renderPanel() const { return renderPanel_; }
  bool panelsVisible() const { return panelsVisible_; }
  void setPanelsVisible(bool visible) { panelsVisible_ = visible; }
  bool quitRequested() const { return quit_; }

  void requestScreenshot(const std::string& path, bool withPanels) {
    captures_.push_back({path, withPanels});
  }
  void setScreenshotPath(const std::string& path) { screenshotPath_ = path; }  // where P and the button write
  std::vector<CaptureRequest> takeCaptures();
  // The renderer reports its own cost for the profiler panel.
  void reportRenderMs(double ms) { renderMs_ = ms; }
  // The renderer reports the overlays' colour-map ranges (the colour bar has no text of its own).
  void reportOverlayInfo(const OverlayInfo& info) { overlayInfo_ = info; }

  // The body selected in the Bodies panel or the view (index into SimulationFrame::bodies), -1 for none.
  int selectedBody() const { return selectedBody_; }
  void selectBody(int index);  // -1, or an index past the current frame's bodies: none
  bool draggingBody() const { return drag_.active; }
  int bodiesPanelRows() const { return bodiesPanelRows_; }  // rows the Bodies panel listed this frame

  // The parameter panel as drawn this frame (widget count and rectangles, for tests).
  const ParameterPanelResult& parameterPanel() const { return parameterPanel_; }
  const ParameterSet& shownParameters() const { return shown_; }
  // Writes the current scene with the current parameter and render values to `path` (what the Save button
  // does);
  // returns false and sets the status line on failure.
  bool saveScene(const std::string& path, bool currentCamera);
  const std::string& statusLine() const { return status_; }
  // Records every `s.every`-th step, starting with the current one (what the Record button does): pauses
  // playback and steps in lockstep with the recording, so every recorded step is visited exactly once. Each
  // one asks for its picture (a capture with `recording` set, out of takeCaptures() like screenshots) when
  // png or mp4 is on, and calls Exporter::exportStep once, with its picture when mp4 is on (after the
  // renderer handed it to writeCapture; a step whose picture never came, by the next frame, is exported
  // without a video frame). Play, Step and Reset are off while recording; loading a scene stops it.
  // Returns false, with the reason in the status line, when it cannot start (nothing chosen, a folder that
  // cannot be created, no ffmpeg for mp4, already recording).
  bool startRecording(const RecordSettings& s);
  bool startRecording(const std::string& folder, int everySteps);  // the PNG sequence alone
  // Stops taking steps and finishes the exports (Exporter::finish: the mp4 is finalized), once the last
  // recorded step's picture, if one is on its way, was written. The status line says what was recorded.
  // Errors while recording (a write failure, ffmpeg failing) stop it the same way, the error in the status.
  void stopRecording();
  bool recording() const { return recording_; }
  // Exports open (recording, or stopped with the last step's picture still to come).
  bool exporting() const { return exporter_ != nullptr; }
  int recordedFrames() const { return recordCount_; }
  // The Record section's fields, as the panel edits them.
  RecordSettings& recordSettings() { return record_; }
  // Writes a capture's picture, read back from the framebuffer (the picture alone or with panels, as
  // requested): the PNG when it has a path, and for a recorded step its mp4 frame and exports. Failures go
  // to the status line (and stop a recording); nothing throws.
  void writeCapture(const CaptureRequest& c, const Image& picture);
  // The last recorded step's export time per kind ("export mesh", ...), ms, as the Profiler panel shows it.
  const std::vector<std::string>& exportStageNames() const { return exportNames_; }
  const std::vector<double>& exportStageMs() const { return exportMs_; }

 private:
  struct Series {
    const char* label;
    std::deque<float> values;
  };
  void takeSnapshot();
  void handleInput(int width, int height);
  void handleBodyMouse(int width, int height);
  void beginBodyDrag(std::size_t index, const Ray& ray);
  void updateBodyDrag(const Ray& ray, float seconds);
  void endBodyDrag();
  void drawBodyMarker(int width, int height);
  void drawBodiesPanel();
  void drawSimulationPanel();
  void drawParametersPanel();
  void drawRenderPanel();
  void drawProfilerPanel();
  void drawPlotsPanel();
  void drawHelpPanel();
  void updateRecording();
  bool recordStep(const std::shared_ptr<const SimulationFrame>& frame);
  void exportStep(const SimulationFrame& frame, const Image* picture);
  void finishExports();
  void failRecording(const std::string& message);
  void screenshotNow(bool withPanels);
  std::vector<std::string> sceneFiles() const;

  SimulationThread& sim_;
  std::string assetDir_;
  std::shared_ptr<const Snapshot> current_;
  std::shared_ptr<const SimulationFrame> lastFrame_;
  std::uint64_t lastSerial_ = 0, lastLoadSerial_ = 0, lastSceneSerial_ = 0;
  ParameterSet shown_;  // the UI's copy of the parameter values, refreshed from snapshots when caught up
  ParameterPanelResult parameterPanel_;
  OrbitCamera orbit_;
  Camera home_;  // the scene's camera, exactly as the file gives it
  bool moved_ = false;
  ParameterSet renderParams_;  // the render.* group: the scene's "render" object, then the panel's edits
  RenderSettings render_;      // read from renderParams_ after every change
  ParameterPanelResult renderPanel_;
  bool panelsVisible_ = true, quit_ = false;
  float speed_ = 0.0f;
  std::string parameterFilter_, openPath_, savePath_ = "edited-scene.json", screenshotPath_ = "eddy-demo.png";
  std::string status_;
  bool saveCurrentCamera_ = false, screenshotPanels_ = false;
  int sceneIndex_ = -1, recordCount_ = 0, screenshotCount_ = 0;
  RecordSettings record_;  // the panel's fields
  RecordSettings active_;  // the recording's, fixed at its start
  bool recording_ = false;
  std::int64_t recordTarget_ = 0;
  std::uint64_t recordLoadSerial_ = 0, recordErrors_ = 0;
  std::unique_ptr<Exporter> exporter_;                    // while exports are open
  std::shared_ptr<const SimulationFrame> pendingExport_;  // a recorded step waiting for its picture (mp4)
  std::vector<std::string> exportNames_;
  std::vector<double> exportMs_;
  std::int64_t exportStep_ = -1;  // the step exportMs_ timed
  std::vector<CaptureRequest> captures_;
  std::vector<std::string> sceneFiles_;  // <assets>/scenes/*.json, sorted
  std::vector<Series> series_;
  std::vector<std::string> stageNames_;
  std::deque<std::vector<double>> stageHistory_;  // last steps' ms per stage, for the averages
  double renderMs_ = 0.0;
  OverlayInfo overlayInfo_;

  // Bodies: the selection, the view's drag and the panel's fields (the UI's copy of the selected body's
  // position and velocity, refreshed from snapshots when caught up and not being edited).
  struct BodyDrag {
    bool active = false, sent = false;
    std::size_t index = 0;
    std::uint64_t loadSerial = 0;
    DragPlane plane;
    glm::vec3 offset{0.0f};           // body centre - the plane point under the mouse at the start
    glm::vec3 target{0.0f};           // where the drag puts the centre now
    glm::vec3 releaseVelocity{0.0f};  // what placeBody gets on release
    DragVelocity velocity;
    glm::vec3 sentPosition{0.0f}, sentVelocity{0.0f};
  };
  int selectedBody_ = -1, bodiesPanelRows_ = 0;
  BodyDrag drag_;
  bool viewPress_ = false;  // the left button went down over the view (not a panel)
  bool bodyFieldsActive_ = false;
  float bodyPosition_[3] = {0.0f, 0.0f, 0.0f}, bodyVelocity_[3] = {0.0f, 0.0f, 0.0f};
};

}  // namespace eddy
