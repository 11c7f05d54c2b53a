// Per-stage wall-clock timing. A frame is a set of named stages; each stage's time within a frame is the sum
// of its scopes (a stage entered twice, e.g. velocity at both RK2 stages, adds up). Frames are kept so that
// the summary can report mean, median and max per stage, in first-seen stage order.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace eddy {

// Milliseconds of steady-clock time since t0.
inline double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

class Profiler {
 public:
  class Scope {
   public:
    Scope(Profiler& p, int stage) : p_(p), stage_(stage), start_(std::chrono::steady_clock::now()) {}
    ~Scope() {
      p_.add(stage_,
             std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count());
    }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    Profiler& p_;
    int stage_;
    std::chrono::steady_clock::time_point start_;
  };

  // Index of a stage by name, registering it on first use (registration order is display order).
  int stage(const std::string& name);
  Scope scope(const std::string& name) { return Scope(*this, stage(name)); }
  void add(int stage, double ms);

  void beginFrame();  // starts a new frame of zeros
  // The current (last begun) frame: ms per stage, indexed like stageNames().
  const std::vector<double>& currentFrame() const { return current_; }
  const std::vector<std::string>& stageNames() const { return names_; }
  std::size_t frameCount() const { return frames_.size() + (inFrame_ ? 1 : 0); }

  struct StageSummary {
    std::string name;
    double meanMs = 0, medianMs = 0, maxMs = 0, totalMs = 0;
  };
  std::vector<StageSummary> summary() const;
  nlohmann::json currentFrameJson() const;  // {"stage": ms, ...}
  nlohmann::json summaryJson() const;
  std::string summaryTable() const;  // aligned text table with a total row
  void clear();

 private:
  std::vector<std::vector<double>> allFrames() const;

  std::vector<std::string> names_;
  std::vector<double> current_;
  std::vector<std::vector<double>> frames_;
  bool inFrame_ = false;
};

}  // namespace eddy
