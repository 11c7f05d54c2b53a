// World::writeState / readState: the checkpoint's simulation sections.
#include <cmath>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "sim/liquid/liquid_stage.h"
#include "sim/stages/health_stage.h"
#include "sim/world.h"

namespace eddy {

namespace {

// Every per-particle field, in archive order: one list for writing and reading, so a field added to
// Vortons or Tracers and listed here is both written and read back.
constexpr auto kVortonFields = [](auto& v, auto&& f) {
  f(v.position);
  f(v.vorticity);
  f(v.radius);
  f(v.volume);
  f(v.densityExcess);
  f(v.temperature);
  f(v.fuel);
  f(v.smoke);
  f(v.flame);
  f(v.age);
};
constexpr auto kTracerFields = [](auto& t, auto&& f) {
  f(t.position);
  f(t.age);
  f(t.density);
};

template <typename P, typename Fields>
void writeParticles(ArchiveWriter& out, const char* section, const P& p, Fields&& fields) {
  out.beginSection(section);
  out.u64(p.size());
  fields(p, [&](const auto& field) { out.array(field); });
}

template <typename P, typename Fields>
P readParticles(ArchiveReader& in, const char* section, Fields&& fields) {
  in.expectSection(section);
  const std::size_t n = in.u64();
  P p;
  fields(p, [&](auto& field) { field = in.array<typename std::decay_t<decltype(field)>::value_type>(n); });
  return p;
}

}  // namespace

void World::writeState(ArchiveWriter& out) const {
  out.beginSection("parameters");
  out.text(params_.toJson().dump());
  out.beginSection("clock");
  const StepStats& s = state_.stats;
  out.i64(s.step);
  out.f64(s.time);
  out.f64(s.dt);
  out.f64(s.buoyancyWork);
  out.f64(s.divergenceBefore);
  out.f64(s.divergenceAfter);
  out.f64(s.thermo.totalHeatReleased);
  out.f64(s.thermo.totalFuelBurned);
  writeParticles(out, "vortons", state_.vortons, kVortonFields);
  writeParticles(out, "tracers", state_.tracers, kTracerFields);
  // A liquid's particle velocities are state (FLIP carries them from step to step); a gas's are derived.
  out.beginSection("liquid");
  const std::size_t liquidCount = liquidMode_ ? state_.velocity.size() : 0;
  out.u64(liquidCount);
  out.array(std::span<const glm::vec3>(state_.velocity.data(), liquidCount));
  // With liquid.transfer = apic, each particle's velocity gradient too (else none).
  const std::size_t affineCount = liquidMode_ && state_.gradient.size() == liquidCount ? liquidCount : 0;
  out.array(std::span<const glm::mat3>(state_.gradient.data(), affineCount));
  // The bodies' motion (their shapes and fits come from the scene).
  out.beginSection("bodies");
  const std::vector<Body>& bodies = bodies_.bodies();
  std::vector<glm::vec3> position, velocity, spin;
  std::vector<glm::quat> orientation;
  std::vector<double> temperature;  // changes for bodies with a heat capacity
  // A dynamic body's last two samples of the flow it sits in (the fluid's acceleration comes from both).
  std::vector<double> flowTime;
  std::vector<glm::vec3> flowVelocity;
  std::vector<glm::mat3> flowGradient;
  for (const Body& b : bodies) {
    for (const Body::FlowSample* f : {&b.flow, &b.flowBefore}) {
      flowTime.push_back(f->time);
      flowVelocity.push_back(f->velocity);
      flowGradient.push_back(f->gradient);
    }
    temperature.push_back(b.temperature);
    position.push_back(b.position);
    orientation.push_back(b.orientation);
    velocity.push_back(b.velocity);
    spin.push_back(b.angularVelocity);
  }
  out.u64(bodies.size());
  out.array(std::span<const glm::vec3>(position));
  out.array(std::span<const glm::quat>(orientation));
  out.array(std::span<const glm::vec3>(velocity));
  out.array(std::span<const glm::vec3>(spin));
  out.array(std::span<const double>(temperature));
  out.array(std::span<const double>(flowTime));
  out.array(std::span<const glm::vec3>(flowVelocity));
  out.array(std::span<const glm::mat3>(flowGradient));
  ops_.writeState(out);
  health_->writeState(out);
}

void World::readState(ArchiveReader& in) {
  in.expectSection("parameters");
  const std::string text = in.text();
  const nlohmann::json values = nlohmann::json::parse(text, nullptr, false);
  if (!values.is_object()) throw InputError(describe(in.file(), "parameters", "is not a JSON object"));
  params_.setAll(values, in.file(), "parameters");
  in.expectSection("clock");
  StepStats s;
  s.step = in.i64();
  s.time = in.f64();
  s.dt = in.f64();
  s.buoyancyWork = in.f64();
  s.divergenceBefore = in.f64();
  s.divergenceAfter = in.f64();
  s.thermo.totalHeatReleased = in.f64();
  s.thermo.totalFuelBurned = in.f64();
  if (s.step < 0 || !std::isfinite(s.time) || !std::isfinite(s.dt)) {
    throw InputError(describe(in.file(), "clock", "holds a negative step or a non-finite time"));
  }
  Vortons v = readParticles<Vortons>(in, "vortons", kVortonFields);
  Tracers t = readParticles<Tracers>(in, "tracers", kTracerFields);
  in.expectSection("liquid");
  const std::uint64_t liquidCount = in.u64();
  if (liquidCount != (liquidMode_ ? v.size() : 0)) {
    throw InputError(describe(in.file(), "liquid",
                              "holds " + std::to_string(liquidCount) + " liquid velocities; expected " +
                                  std::to_string(liquidMode_ ? v.size() : 0)));
  }
  std::vector<glm::vec3> liquidVelocity = in.array<glm::vec3>(liquidCount);
  std::vector<glm::mat3> liquidAffine = in.array<glm::mat3>();
  if (!liquidAffine.empty() && liquidAffine.size() != liquidCount) {
    throw InputError(describe(in.file(), "liquid",
                              "holds " + std::to_string(liquidAffine.size()) +
                                  " liquid velocity gradients; expected 0 or " +
                                  std::to_string(liquidCount)));
  }
  in.expectSection("bodies");
  std::vector<Body> bodies = bodies_.bodies();
  const std::uint64_t count = in.u64();
  if (count != bodies.size()) {
    throw InputError(describe(
        in.file(), "bodies",
        "holds " + std::to_string(count) + " bodies; the scene has " + std::to_string(bodies.size())));
  }
  const auto position = in.array<glm::vec3>(count);
  const auto orientation = in.array<glm::quat>(count);
  const auto velocity = in.array<glm::vec3>(count);
  const auto spin = in.array<glm::vec3>(count);
  const auto temperature = in.array<double>(count);
  const auto flowTime = in.array<double>(2 * count);
  const auto flowVelocity = in.array<glm::vec3>(2 * count);
  const auto flowGradient = in.array<glm::mat3>(2 * count);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!std::isfinite(glm::dot(position[i], position[i])) ||
        !std::isfinite(glm::dot(velocity[i], velocity[i])))
      throw InputError(describe(in.file(), "bodies", "holds a non-finite body state"));
    bodies[i].position = position[i];
    bodies[i].orientation = orientation[i];
    bodies[i].velocity = velocity[i];
    bodies[i].angularVelocity = spin[i];
    if (!(temperature[i] >= 0.0 && temperature[i] <= 1e4))
      throw InputError(describe(in.file(), "bodies", "holds a body temperature outside [0, 10^4] K"));
    bodies[i].temperature = temperature[i];
    Body::FlowSample* samples[2] = {&bodies[i].flow, &bodies[i].flowBefore};
    for (std::size_t k = 0; k < 2; ++k) {
      const std::size_t at = 2 * i + k;
      const glm::mat3& g = flowGradient[at];
      if (!std::isfinite(flowTime[at]) || !std::isfinite(glm::dot(flowVelocity[at], flowVelocity[at])) ||
          !std::isfinite(glm::dot(g[0], g[0]) + glm::dot(g[1], g[1]) + glm::dot(g[2], g[2])))
        throw InputError(describe(in.file(), "bodies", "holds a non-finite sample of a body's flow"));
      *samples[k] = {flowTime[at], flowVelocity[at], g};
    }
  }
  bodies_.setStates(bodies);
  bodyViews_ = bodies_.views();
  if (liquidMode_) liquid_->moveSolids();  // the liquid's solids where the bodies are now
  ops_.readState(in);
  // The derived state is rebuilt from the particles (the rebuild leaves the clock alone), then the health
  // stage's running state is read back.
  state_.vortons = std::move(v);
  state_.tracers = std::move(t);
  if (liquidMode_) {
    state_.velocity = std::move(liquidVelocity);
    state_.gradient = std::move(liquidAffine);
  }
  state_.stats = s;
  profiler_.clear();
  rebuildDerived();
  health_->readState(in);
  in.expectEnd();
}

}  // namespace eddy
