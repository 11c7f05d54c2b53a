#include "apps/eddy-demo/simulation_thread.h"

#include <chrono>
#include <exception>

#include "engine/error.h"
#include "engine/parallel.h"
#include "sim/world.h"
#include "engine/profiler.h"

namespace eddy {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

FrameView SimulationFrame::view() const {
  FrameView f;
  f.sdf = &sdf;
  f.density = &density;
  auto volume = [](const UniformGrid<float>& g) { return g.empty() ? nullptr : &g; };
  f.temperature = volume(temperature);
  f.smoke = volume(smoke);
  f.flame = volume(flame);
  f.ambientTemperature = ambientTemperature;
  f.hasSurface = hasSurface;
  f.sdfMaxDistance = sdfMaxDistance;
  f.vortonPositions = vortonPositions;
  f.vortonVorticity = vortonVorticity;
  f.tracerPositions = tracerPositions;
  f.bodies = bodies;
  f.velocity = hasVelocity ? &velocity : nullptr;
  f.step = step;
  f.time = time;
  return f;
}

SimulationThread::SimulationThread(int threads) : world_(std::make_unique<World>()) {
  parallel::setThreadCount(threads);
  auto s = std::make_shared<Snapshot>();
  s->parameters = world_->parameters().toJson();
  snapshot_ = std::move(s);
  thread_ = std::thread([this] { run(); });
}

SimulationThread::~SimulationThread() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SimulationThread::push(Command c) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(c));
    ++queued_;
  }
  wake_.notify_all();
}

void SimulationThread::load(const SceneFile& scene, std::uint64_t seed) {
  Command c{Command::Kind::Load};
  c.scene = scene;
  c.seed = seed;
  push(std::move(c));
}

void SimulationThread::loadFile(const std::string& path, std::uint64_t seed) {
  Command c{Command::Kind::LoadFile};
  c.text = path;
  c.seed = seed;
  push(std::move(c));
}

void SimulationThread::play() {
  push(Command{Command::Kind::Play});
}
void SimulationThread::pause() {
  push(Command{Command::Kind::Pause});
}
void SimulationThread::togglePlay() {
  push(Command{Command::Kind::Toggle});
}
void SimulationThread::reset() {
  push(Command{Command::Kind::Reset});
}

void SimulationThread::setFullParticles(bool on) {
  Command c{Command::Kind::Particles};
  c.number = on ? 1.0 : 0.0;
  push(std::move(c));
}

void SimulationThread::stepOnce(int steps) {
  Command c{Command::Kind::Step};
  c.number = steps;
  push(std::move(c));
}

void SimulationThread::setParameter(const std::string& name, const nlohmann::json& value) {
  Command c{Command::Kind::Set};
  c.text = name;
  c.value = value;
  push(std::move(c));
}

void SimulationThread::placeBody(std::size_t index, const glm::vec3& position, const glm::vec3& velocity) {
  Command c{Command::Kind::PlaceBody};
  c.index = index;
  c.position = position;
  c.velocity = velocity;
  push(std::move(c));
}

void SimulationThread::setSpeed(double speed) {
  Command c{Command::Kind::Speed};
  c.number = speed;
  push(std::move(c));
}

std::shared_ptr<const Snapshot> SimulationThread::snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

bool SimulationThread::stepInFlight() const {
  std::lock_guard lock(mutex_);
  return inFlight_;
}

bool SimulationThread::playing() const {
  std::lock_guard lock(mutex_);
  return playing_;
}

std::uint64_t SimulationThread::commandsQueued() const {
  std::lock_guard lock(mutex_);
  return queued_;
}

std::string SimulationThread::lastError() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void SimulationThread::clearError() {
  std::lock_guard lock(mutex_);
  error_.clear();
}

std::uint64_t SimulationThread::errorCount() const {
  std::lock_guard lock(mutex_);
  return errors_;
}

void SimulationThread::waitIdle() const {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [&] {
    return queue_.empty() && applied_ == queued_ && !inFlight_ && pendingSteps_ == 0 && !playing_;
  });
}

void SimulationThread::fail(const std::string& message) {
  std::lock_guard lock(mutex_);
  error_ = message;
  ++errors_;
  playing_ = false;
  pendingSteps_ = 0;
}

void SimulationThread::copyParticles(SimulationFrame& f) const {
  f.vortons = world_->vortons();
  f.tracers = world_->tracers();
  f.hasParticles = true;
}

void SimulationThread::copyBodies(SimulationFrame& f) const {
  const FrameView v = world_->frameView();
  f.bodies.assign(v.bodies.begin(), v.bodies.end());
  f.bodyStates = world_->bodies().bodies();
}

void SimulationThread::publish(bool newFrame, double wallMs) {
  // Runs on the simulation thread between steps: the World is quiescent, copying it is safe without a lock.
  if (newFrame) {
    auto f = std::make_shared<SimulationFrame>();
    const FrameView v = world_->frameView();
    if (v.sdf) f->sdf = *v.sdf;
    if (v.density) f->density = *v.density;
    if (v.temperature) f->temperature = *v.temperature;
    if (v.smoke) f->smoke = *v.smoke;
    if (v.flame) f->flame = *v.flame;
    f->ambientTemperature = v.ambientTemperature;
    f->hasSurface = v.hasSurface;
    f->sdfMaxDistance = v.sdfMaxDistance;
    f->vortonPositions.assign(v.vortonPositions.begin(), v.vortonPositions.end());
    f->vortonVorticity.assign(v.vortonVorticity.begin(), v.vortonVorticity.end());
    f->tracerPositions.assign(v.tracerPositions.begin(), v.tracerPositions.end());
    copyBodies(*f);
    if (v.velocity) {
      f->velocity = *v.velocity;
      f->hasVelocity = true;
    }
    if (fullParticles_) copyParticles(*f);
    f->step = v.step;
    f->time = v.time;
    f->stats = world_->statsJson();
    f->stageNames = world_->profiler().stageNames();
    f->stageMs = world_->profiler().currentFrame();
    f->stageMs.resize(f->stageNames.size(), 0.0);
    f->stepParameters = world_->parameters().toJson();
    f->wallMs = wallMs;
    frame_ = std::move(f);
  }
  auto s = std::make_shared<Snapshot>();
  s->frame = frame_;
  s->parameters = world_->parameters().toJson();
  s->scene = scene_;
  std::lock_guard lock(mutex_);
  s->serial = ++serial_;
  s->commandsApplied = applied_;
  s->loadSerial = loadSerial_;
  s->sceneSerial = sceneSerial_;
  s->playing = playing_;
  snapshot_ = std::move(s);
}

void SimulationThread::run() {
  Clock::time_point anchorWall = Clock::now();
  double anchorSim = 0.0;
  auto reanchor = [&] {
    anchorWall = Clock::now();
    anchorSim = frame_ ? frame_->time : 0.0;
  };

  std::unique_lock lock(mutex_);
  while (true) {
    if (stop_) return;
    if (!queue_.empty() && pendingSteps_ == 0) {
      // Take commands up to and including the next step request: what was queued before it applies before
      // those steps, what was queued after it waits for them. While playing, everything applies between
      // two steps.
      std::deque<Command> batch;
      while (!queue_.empty()) {
        const bool isStep = queue_.front().kind == Command::Kind::Step;
        batch.push_back(std::move(queue_.front()));
        queue_.pop_front();
        if (isStep) break;
      }
      inFlight_ = true;
      lock.unlock();
      bool newFrame = false, bodiesMoved = false;
      const auto start = Clock::now();
      for (Command& c : batch) {
        try {
          switch (c.kind) {
            case Command::Kind::Load:
            case Command::Kind::LoadFile: {
              SceneFile scene = c.kind == Command::Kind::Load ? c.scene : loadSceneFile(c.text);
              try {
                world_->load(scene, c.seed);
              } catch (...) {
                // A scene that fails half-way through World::load leaves the World half-replaced: go back
                // to the previous scene (at its step 0) so frame and parameters stay consistent.
                if (loaded_) {
                  world_->load(scene_, seed_);
                  newFrame = true;
                  std::lock_guard g(mutex_);
                  ++loadSerial_;
                  pendingSteps_ = 0;
                }
                throw;
              }
              scene_ = std::move(scene);
              seed_ = c.seed;
              newFrame = true;
              std::lock_guard g(mutex_);
              loaded_ = true;
              ++loadSerial_;
              ++sceneSerial_;
              pendingSteps_ = 0;
              break;
            }
            case Command::Kind::Reset: {
              if (!loaded_) break;
              world_->reset();
              newFrame = true;
              std::lock_guard g(mutex_);
              ++loadSerial_;
              pendingSteps_ = 0;
              break;
            }
            case Command::Kind::Set:
              world_->parameters().set(c.text, c.value, "demo");
              break;
            case Command::Kind::PlaceBody:
              if (!loaded_ || c.index >= world_->bodies().bodies().size()) break;
              world_->placeBody(c.index, c.position, c.velocity);
              bodiesMoved = true;
              break;
            case Command::Kind::Play: {
              std::lock_guard g(mutex_);
              playing_ = loaded_;
              break;
            }
            case Command::Kind::Pause: {
              std::lock_guard g(mutex_);
              playing_ = false;
              break;
            }
            case Command::Kind::Toggle: {
              std::lock_guard g(mutex_);
              playing_ = !playing_ && loaded_;
              break;
            }
            case Command::Kind::Step: {
              std::lock_guard g(mutex_);
              playing_ = false;
              if (loaded_) pendingSteps_ += int(c.number);
              break;
            }
            case Command::Kind::Speed: {
              std::lock_guard g(mutex_);
              speed_ = c.number;
              break;
            }
            case Command::Kind::Particles:
              fullParticles_ = c.number != 0.0;
              // The last frame still shows the World's state unless this batch changed it (then the publish
              // below copies a new frame, particles included): give it the particles in a copy, as frames
              // never change once published.
              if (fullParticles_ && !newFrame && frame_ && !frame_->hasParticles) {
                auto f = std::make_shared<SimulationFrame>(*frame_);
                copyParticles(*f);
                frame_ = std::move(f);
              }
              break;
          }
        } catch (const std::exception& e) {
          fail(e.what());
        }
        std::lock_guard g(mutex_);
        ++applied_;
      }
      // Bodies placed without a load or reset: the frame shows the same step with the bodies where they are
      // now (a copy, as frames never change once published; its stats and timings stay the step's).
      if (bodiesMoved && !newFrame && frame_) {
        auto f = std::make_shared<SimulationFrame>(*frame_);
        copyBodies(*f);
        frame_ = std::move(f);
      }
      // Always publish: commandsApplied (and maybe playing or the parameters) changed; a new frame only when
      // the World's state did.
      publish(newFrame, newFrame ? msSince(start) : 0.0);
      reanchor();
      lock.lock();
      inFlight_ = false;
      idle_.notify_all();
      continue;
    }
    const bool wantStep = loaded_ && (pendingSteps_ > 0 || playing_);
    if (!wantStep) {
      idle_.notify_all();
      wake_.wait(lock);
      continue;
    }
    if (pendingSteps_ == 0 && speed_ > 0.0) {
      // Playing at a set speed: wait until wall time catches up with simulated time (commands still wake us).
      const double ahead = (frame_ ? frame_->time : 0.0) - anchorSim;
      const auto due = anchorWall + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(ahead / speed_));
      if (Clock::now() < due) {
        wake_.wait_until(lock, due);
        continue;
      }
    }
    if (pendingSteps_ > 0) --pendingSteps_;
    inFlight_ = true;
    lock.unlock();
    const auto start = Clock::now();
    try {
      world_->step();
      publish(true, msSince(start));
    } catch (const std::exception& e) {
      fail(std::string("step failed: ") + e.what());
      publish(true, msSince(start));
    }
    lock.lock();
    inFlight_ = false;
    idle_.notify_all();
  }
}

}  // namespace eddy
