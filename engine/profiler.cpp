#include "engine/profiler.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace eddy {

int Profiler::stage(const std::string& name) {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return int(i);
  }
  names_.push_back(name);
  current_.push_back(0.0);
  return int(names_.size() - 1);
}

void Profiler::add(int stage, double ms) {
  if (stage >= 0 && std::size_t(stage) < current_.size()) current_[std::size_t(stage)] += ms;
}

void Profiler::beginFrame() {
  if (inFrame_) frames_.push_back(current_);
  std::fill(current_.begin(), current_.end(), 0.0);
  inFrame_ = true;
}

std::vector<std::vector<double>> Profiler::allFrames() const {
  auto f = frames_;
  if (inFrame_) f.push_back(current_);
  return f;
}

std::vector<Profiler::StageSummary> Profiler::summary() const {
  const auto frames = allFrames();
  std::vector<StageSummary> out;
  for (std::size_t s = 0; s < names_.size(); ++s) {
    StageSummary r;
    r.name = names_[s];
    std::vector<double> v;
    for (const auto& f : frames) v.push_back(s < f.size() ? f[s] : 0.0);
    if (!v.empty()) {
      for (double x : v) r.totalMs += x;
      r.meanMs = r.totalMs / double(v.size());
      r.maxMs = *std::max_element(v.begin(), v.end());
      std::sort(v.begin(), v.end());
      const std::size_t n = v.size();
      r.medianMs = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    }
    out.push_back(r);
  }
  return out;
}

nlohmann::json Profiler::currentFrameJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t s = 0; s < names_.size(); ++s) j[names_[s]] = current_[s];
  return j;
}

nlohmann::json Profiler::summaryJson() const {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& r : summary()) {
    stages.push_back({{"stage", r.name},
                      {"mean_ms", r.meanMs},
                      {"median_ms", r.medianMs},
                      {"max_ms", r.maxMs},
                      {"total_ms", r.totalMs}});
  }
  return stages;
}

std::string Profiler::summaryTable() const {
  const auto rows = summary();
  std::string out;
  char line[160];
  std::snprintf(line, sizeof line, "%-14s %10s %10s %10s %12s %7s\n", "stage", "mean ms", "median ms",
                "max ms", "total ms", "share");
  out += line;
  double total = 0, totalMean = 0;
  for (const auto& r : rows) {
    total += r.totalMs;
    totalMean += r.meanMs;
  }
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-14s %10.3f %10.3f %10.3f %12.1f %6.1f%%\n", r.name.c_str(), r.meanMs,
                  r.medianMs, r.maxMs, r.totalMs, total > 0 ? 100.0 * r.totalMs / total : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%-14s %10.3f %10s %10s %12.1f %6.1f%%\n", "total", totalMean, "", "",
                total, 100.0);
  out += line;
  return out;
}

void Profiler::clear() {
  frames_.clear();
  std::fill(current_.begin(), current_.end(), 0.0);
  inFrame_ = false;
}

}  // namespace eddy
