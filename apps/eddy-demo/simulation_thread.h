// SimulationThread: a World stepping on its own thread, driven by a command queue, publishing immutable
// snapshots (in the manner of Omega3D's Simulation: the UI polls and keeps drawing while a step runs).
//
// Promises:
// - Commands (load, play, pause, step, reset, set parameter, place body, speed, full particles) are queued
// and applied
//   in order on the simulation thread, only between steps; a step never sees a half-applied command. A step
//   request is a barrier: commands queued after stepOnce(n) apply after those n steps (so "set, step, set,
//   step" runs each step with its own value); while playing, all queued commands apply before the next step.
// - After every step, load and reset (and, sharing the frame, after other commands) the thread publishes a
//   Snapshot: deep copies of the SDF and density grids, vorton positions and |omega|, tracer positions, the
//   stats JSON, the per-stage profile and the parameter values that step used (and, only while
//   setFullParticles(true) asks for them, full copies of the vortons and tracers). A Snapshot never changes
//   once published and is shared by pointer, so the UI reads it without locks while the next step runs; the
//   World itself is touched by the simulation thread only.
// - Errors (a bad parameter value, a non-finite step) pause the simulation and are reported through
//   lastError(); the thread keeps running. A scene that fails inside World::load sends the World back to the
//   previous scene at its step 0 (edits since its load are lost), so frame and parameters stay consistent.
// Cost: one publish copies the grids (~8 MB for 128^3 floats each) once per step; the full particle copies
// (48 bytes per vorton, 20 per tracer) only while asked for. A placed body between steps copies the current
// frame once per batch of commands (the Bodies panel's drag sends at most one per UI frame).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "engine/frame_view.h"
#include "engine/scene.h"
#include "engine/uniform_grid.h"
#include "sim/bodies/bodies.h"
#include "sim/vortons.h"

namespace eddy {

class World;

// What one step produced: heavy, copied once per step, shared between snapshots that differ only in
// parameter values.
struct SimulationFrame {
  UniformGrid<float> sdf, density;
  // The volume fields (FrameView::temperature, smoke, flame); empty when the World has none.
  UniformGrid<float> temperature, smoke, flame;
  float ambientTemperature = 293.15f;
  bool hasSurface = false;
  float sdfMaxDistance = 0.0f;
  std::vector<glm::vec3> vortonPositions;
  std::vector<float> vortonVorticity;
  std::vector<glm::vec3> tracerPositions;
  std::vector<BodyView> bodies;
  // World::bodies().bodies() as of this frame, index for index with `bodies`: what the view lacks (name,
  // motion kind, density, restitution) for the Bodies panel.
  std::vector<Body> bodyStates;
  UniformGrid<glm::vec3> velocity;  // the lattice velocity, when the World offers one (hasVelocity)
  bool hasVelocity = false;
  // Every field of the particles (the particles export), filled only while setFullParticles(true) is on.
  Vortons vortons;
  Tracers tracers;
  bool hasParticles = false;
  std::int64_t step = 0;
  double time = 0.0;
  nlohmann::json stats;                 // World::statsJson() of this step
  std::vector<std::string> stageNames;  // profiler stages, display order
  std::vector<double> stageMs;          // this step's ms per stage, indexed like stageNames
  nlohmann::json stepParameters;        // the parameter values this step ran with
  double wallMs = 0.0;                  // wall time of the whole step (or load/reset)

  // Read-only view of this frame for the Raymarcher; valid as long as this object lives.
  FrameView view() const;
};

struct Snapshot {
  std::shared_ptr<const SimulationFrame> frame;  // never null once the first scene loaded
  nlohmann::json parameters;                     // current values (after edits applied since the step)
  std::uint64_t serial = 0;                      // increases with every publish
  std::uint64_t commandsApplied = 0;             // commands taken off the queue so far (see commandsQueued())
  std::uint64_t loadSerial = 0;                  // increases with every load and reset: plots restart
  std::uint64_t sceneSerial = 0;  // increases with every load: camera and render follow the scene
  SceneFile scene;                // the scene as loaded (path, emitters, camera, render, ...)
  bool playing = false;
};

class SimulationThread {
 public:
  // `threads`: worker threads for the World's parallel loops (0 = all cores), set once before the thread
  // starts.
  explicit SimulationThread(int threads = 0);
  ~SimulationThread();  // finishes the step in flight, then stops and joins
  SimulationThread(const SimulationThread&) = delete;
  SimulationThread& operator=(const SimulationThread&) = delete;

  // Queued commands. Each returns at once; the command takes effect before the next step.
  void load(const SceneFile& scene, std::uint64_t seed = 1);
  void loadFile(const std::string& path, std::uint64_t seed = 1);  // reads the file on the sim thread
  void play();
  void pause();
  void togglePlay();
  void stepOnce(int steps = 1);  // pauses and runs `steps` more steps
  void reset();                  // back to the loaded state, keeping the current parameter values
  void setParameter(const std::string& name, const nlohmann::json& value);
  // Moves body `index` (of SimulationFrame::bodies) to `position` with `velocity` (World::placeBody): the
  // Bodies panel's edits and the view's drag. The next snapshot's frame shows the body there (a copy of the
  // current frame with the bodies replaced, when no step ran in between); an index past the scene's bodies
  // does nothing.
  void placeBody(std::size_t index, const glm::vec3& position, const glm::vec3& velocity);
  // Playback speed: simulated seconds per wall second while playing; 0 = as fast as the steps go.
  void setSpeed(double speed);
  // Whether frames carry full copies of the vortons and tracers (SimulationFrame::vortons, tracers,
  // hasParticles); off at start. Turning it on also gives the current frame its particles (a new frame object
  // for the same step, which the next snapshot shares), so the step a recording starts at has them too.
  void setFullParticles(bool on);

  // The latest published snapshot (never null; before the first load its frame is null).
  std::shared_ptr<const Snapshot> snapshot() const;
  bool stepInFlight() const;  // a step (or load/reset) is running now
  bool playing() const;
  // Commands queued so far; a snapshot with commandsApplied == commandsQueued() reflects all of them.
  std::uint64_t commandsQueued() const;
  std::string lastError() const;
  void clearError();
  // Errors reported so far (each one pauses the simulation), cleared or not: a change means a new error.
  std::uint64_t errorCount() const;

  // Blocks until every command queued so far has been applied, all requested single steps ran, nothing is in
  // flight and the simulation is paused (while playing it returns only after a pause). For tests and the
  // --frames mode; the UI itself never waits.
  void waitIdle() const;

 private:
  // One queued command. The World-changing kinds run on the simulation thread without the lock; the flag
  // kinds (play, pause, speed) under it. Both only between steps.
  struct Command {
    enum class Kind { Load, LoadFile, Play, Pause, Toggle, Step, Reset, Set, PlaceBody, Speed, Particles };
    explicit Command(Kind k) : kind(k) {}
    Kind kind;
    SceneFile scene;
    std::string text;  // path for LoadFile, name for Set
    nlohmann::json value;
    std::uint64_t seed = 1;
    double number = 0.0;                       // steps for Step, speed for Speed, 1 (on) or 0 for Particles
    std::size_t index = 0;                     // PlaceBody: the body
    glm::vec3 position{0.0f}, velocity{0.0f};  // PlaceBody
  };
  void push(Command c);
  void run();
  void publish(bool newFrame, double wallMs);
  void copyParticles(SimulationFrame& f) const;
  void copyBodies(SimulationFrame& f) const;
  void fail(const std::string& message);

  mutable std::mutex mutex_;
  mutable std::condition_variable wake_, idle_;
  std::deque<Command> queue_;
  std::shared_ptr<const Snapshot> snapshot_;
  std::string error_;
  bool stop_ = false, playing_ = false, inFlight_ = false, loaded_ = false;
  int pendingSteps_ = 0;
  double speed_ = 0.0;
  std::uint64_t queued_ = 0, applied_ = 0, serial_ = 0, loadSerial_ = 0, sceneSerial_ = 0, errors_ = 0;
  std::uint64_t seed_ = 1;                        // sim thread only: the seed scene_ was loaded with
  bool fullParticles_ = false;                    // sim thread only: frames carry full particle copies
  SceneFile scene_;                               // sim thread only
  std::shared_ptr<const SimulationFrame> frame_;  // sim thread only: the last published frame
  std::unique_ptr<World> world_;                  // sim thread only after construction
  std::thread thread_;
};

}  // namespace eddy
