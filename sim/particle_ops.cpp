#include "sim/particle_ops.h"

#include <glm/vector_relational.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"

namespace eddy {
namespace {

constexpr double kMaxRate = 1e8;
constexpr int kMaxCount = 10'000'000;
// Rates times dt rarely add up to whole numbers exactly in floating point; without slack a rate of 1 per
// 2.5 steps would emit its 8th particle one step late.
constexpr double kCarrySlack = 1e-6;

float uniform(std::mt19937_64& rng, float lo, float hi) {
  // 24 random bits -> [0, 1): the same on every platform, unlike std::uniform_real_distribution.
  const float u = float(rng() >> 40) * (1.0f / 16777216.0f);
  return lo + (hi - lo) * u;
}

float spread(std::mt19937_64& rng, float base, float s) {
  return s > 0.0f ? base + uniform(rng, -s, s) : base;
}

ParticleTarget readTarget(FieldReader& r) {
  return r.text("target", {"tracers", "vortons"}, std::string("tracers")) == "vortons"
             ? ParticleTarget::Vortons
             : ParticleTarget::Tracers;
}

void basis(const glm::vec3& axis, glm::vec3& e1, glm::vec3& e2) {
  const glm::vec3 helper = std::abs(axis.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  e1 = glm::normalize(glm::cross(helper, axis));
  e2 = glm::cross(axis, e1);
}

}  // namespace

void ParticleOps::load(const nlohmann::json& operations, const std::string& file, std::uint64_t seed,
                       const ParticleBudget& budget) {
  ops_.clear();
  file_ = file;
  budget_ = budget;
  if (!operations.is_array())
    throw InputError(describe(file, "operations", "expected an array of operation objects"));
  for (std::size_t n = 0; n < operations.size(); ++n) {
    const std::string prefix = "operations[" + std::to_string(n) + "]";
    FieldReader r(operations[n], file, prefix);
    Op op;
    op.rng.seed(seed * 1000003u + n);
    const std::string type =
        r.text("type", {"emit", "kill_age", "kill_outside", "wind", "jet", "heat_source", "burner"});
    if (type == "heat_source" || type == "burner") {
      // Hot (heat_source) or fuel-laden (burner) parcels of fluid from a disc; without vorticity of their
      // own, they rise by the buoyancy the thermal stages give them.
      const bool burner = type == "burner";
      op.kind = Kind::Emit;
      op.target = ParticleTarget::Vortons;
      op.shape = Shape::Disc;
      op.rate = r.number("rate", 0.0, kMaxRate, std::nullopt, "1/s");
      op.center = r.vec3("center", -1e4, 1e4, std::nullopt, "m");
      op.radius = float(r.number("radius", 1e-4, 1e4, std::nullopt, "m"));
      const glm::vec3 axis = r.vec3("axis", -1.0, 1.0, glm::vec3(0, 1, 0));
      if (glm::length(axis) < 1e-6f) throw InputError(describe(file, prefix + ".axis", "must not be zero"));
      op.axis = glm::normalize(axis);
      op.core = float(r.number("core_radius", 1e-5, 1e3, std::nullopt, "m"));
      op.temperature = float(
          r.number("temperature", burner ? 0.0 : 1e-3, 1e4, burner ? 0.0 : std::optional<double>(), "K"));
      op.fuel = float(r.number("fuel", burner ? 1e-6 : 0.0, 1.0, burner ? std::optional<double>() : 0.0));
      op.smoke = float(r.number("smoke", 0.0, 1e3, 0.0, "kg/m^3"));
      op.temperatureSpread = float(r.number("temperature_spread", 0.0, 1e4, 0.0, "K"));
    } else if (type == "emit") {
      op.kind = Kind::Emit;
      op.target = readTarget(r);
      op.rate = r.number("rate", 0.0, kMaxRate, 0.0, "1/s");
      op.count = r.integer("count", 0, kMaxCount, 0);
      const std::string shape = r.text("shape", {"sphere", "box", "disc"}, std::string("sphere"));
      op.shape = shape == "box" ? Shape::Box : shape == "disc" ? Shape::Disc : Shape::Sphere;
      op.center = r.vec3("center", -1e4, 1e4, glm::vec3(0.0f), "m");
      op.radius = float(r.number("radius", 0.0, 1e4, 0.1, "m"));
      op.size = r.vec3("size", 0.0, 1e4, glm::vec3(0.2f), "m");
      const glm::vec3 axis = r.vec3("axis", -1.0, 1.0, glm::vec3(0, 1, 0));
      if (glm::length(axis) < 1e-6f) throw InputError(describe(file, prefix + ".axis", "must not be zero"));
      op.axis = glm::normalize(axis);
      if (const nlohmann::json* t = r.raw("template")) {
        FieldReader tr(*t, file, prefix + ".template");
        op.vorticity = tr.vec3("vorticity", -1e6, 1e6, glm::vec3(0.0f), "1/s");
        op.density = float(tr.number("density_excess", -1e5, 1e5, 0.0, "kg/m^3"));
        op.core = float(tr.number("core_radius", 1e-5, 1e3, 0.05, "m"));
        op.temperature = float(tr.number("temperature", -1e4, 1e4, 0.0, "K"));
        op.fuel = float(tr.number("fuel", 0.0, 1.0, 0.0));
        op.smoke = float(tr.number("smoke", 0.0, 1e3, 0.0, "kg/m^3"));
        tr.finish();
      }
      if (const nlohmann::json* s = r.raw("spread")) {
        FieldReader sr(*s, file, prefix + ".spread");
        op.vorticitySpread = sr.vec3("vorticity", 0.0, 1e6, glm::vec3(0.0f), "1/s");
        op.densitySpread = float(sr.number("density_excess", 0.0, 1e5, 0.0, "kg/m^3"));
        op.coreSpread = float(sr.number("core_radius", 0.0, 1e3, 0.0, "m"));
        op.temperatureSpread = float(sr.number("temperature", 0.0, 1e4, 0.0, "K"));
        op.fuelSpread = float(sr.number("fuel", 0.0, 1.0, 0.0));
        sr.finish();
        if (op.coreSpread >= op.core) {
          throw InputError(
              describe(file, prefix + ".spread.core_radius", "must be smaller than template.core_radius"));
        }
      }
    } else if (type == "kill_age") {
      op.kind = Kind::KillAge;
      op.target = readTarget(r);
      op.maxAge = float(r.number("max_age", 0.0, 1e9, std::nullopt, "s"));
    } else if (type == "kill_outside") {
      op.kind = Kind::KillOutside;
      op.target = readTarget(r);
      op.boxMin = r.vec3("min", -1e4, 1e4, std::nullopt, "m");
      op.boxMax = r.vec3("max", -1e4, 1e4, std::nullopt, "m");
      if (!glm::all(glm::lessThan(op.boxMin, op.boxMax)))
        throw InputError(describe(file, prefix + ".max", "must exceed min in every component"));
      op.fadeWidth = float(r.number("fade_width", 0.0, 1e4, 0.0, "m"));
      op.fadeRate = float(r.number("fade_rate", 0.0, 1e4, op.fadeWidth > 0.0f ? 2.0 : 0.0, "1/s"));
      if (op.fadeWidth > 0.0f &&
          glm::any(glm::lessThan(op.boxMax - op.boxMin, glm::vec3(2.0f * op.fadeWidth))))
        throw InputError(
            describe(file, prefix + ".fade_width", "must be at most half the box's smallest edge"));
    } else if (type == "wind") {
      op.kind = Kind::Wind;
      op.target = readTarget(r);
      op.velocity = r.vec3("velocity", -1e4, 1e4, std::nullopt, "m/s");
    } else {
      op.kind = Kind::Jet;
      op.target = ParticleTarget::Vortons;
      op.center = r.vec3("center", -1e4, 1e4, std::nullopt, "m");
      const glm::vec3 axis = r.vec3("axis", -1.0, 1.0, glm::vec3(0, 1, 0));
      if (glm::length(axis) < 1e-6f) throw InputError(describe(file, prefix + ".axis", "must not be zero"));
      op.axis = glm::normalize(axis);
      op.radius = float(r.number("radius", 1e-4, 1e3, std::nullopt, "m"));
      op.speed = float(r.number("speed", 0.0, 1e3, std::nullopt, "m/s"));
      op.core = float(r.number("core_radius", 1e-5, 1e3, 0.25 * op.radius, "m"));
      if (op.core > op.radius)
        throw InputError(describe(file, prefix + ".core_radius", "must not exceed radius"));
      op.ringVortons = std::size_t(std::max(6.0, std::round(2.0 * std::numbers::pi * op.radius / op.core)));
      if (op.ringVortons > budget_.maxVortons) {
        throw InputError(describe(file, prefix + ".core_radius",
                                  "each shed ring would hold " + std::to_string(op.ringVortons) +
                                      " vortons (2 pi radius / core_radius), more than the budget of " +
                                      std::to_string(budget_.maxVortons) +
                                      " vortons; increase core_radius (" + kRaiseVortonBudget + ")"));
      }
      op.density = float(r.number("density_excess", -1e5, 1e5, 0.0, "kg/m^3"));
    }
    r.finish();
    ops_.push_back(std::move(op));
  }
}

glm::vec3 ParticleOps::samplePosition(Op& op) {
  switch (op.shape) {
    case Shape::Box:
      return op.center + glm::vec3(uniform(op.rng, -0.5f, 0.5f) * op.size.x,
                                   uniform(op.rng, -0.5f, 0.5f) * op.size.y,
                                   uniform(op.rng, -0.5f, 0.5f) * op.size.z);
    case Shape::Disc: {
      glm::vec3 e1, e2;
      basis(op.axis, e1, e2);
      const float r = op.radius * std::sqrt(uniform(op.rng, 0.0f, 1.0f));
      const float phi = uniform(op.rng, 0.0f, 2.0f * std::numbers::pi_v<float>);
      return op.center + r * (std::cos(phi) * e1 + std::sin(phi) * e2);
    }
    case Shape::Sphere:
      break;
  }
  for (;;) {  // rejection sampling of the unit ball (accepts 52% of tries)
    const glm::vec3 p(uniform(op.rng, -1, 1), uniform(op.rng, -1, 1), uniform(op.rng, -1, 1));
    if (glm::dot(p, p) <= 1.0f) return op.center + op.radius * p;
  }
}

void ParticleOps::checkBudget(std::size_t index, const char* field, double n, const Vortons& v,
                              const Tracers& t) const {
  const bool vortons = ops_[index].target == ParticleTarget::Vortons;
  const double have = double(vortons ? v.size() : t.size());
  const std::size_t limit = vortons ? budget_.maxVortons : budget_.maxTracers;
  if (have + n <= double(limit)) return;
  const char* kind = vortons ? "vortons" : "tracers";
  throw InputError(describe(file_, "operations[" + std::to_string(index) + "]." + field,
                            "emitting " + std::to_string(std::llround(n)) + " more " + kind + " (with " +
                                std::to_string(std::llround(have)) + " live) would pass the budget of " +
                                std::to_string(limit) + " " + kind +
                                " for the whole scene; lower the count or rate, or remove old particles "
                                "with kill_age (" +
                                (vortons ? kRaiseVortonBudget : kRaiseTracerBudget) + ")"));
}

void ParticleOps::emit(Op& op, std::size_t n, Vortons& v, Tracers& t) {
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 x = samplePosition(op);
    if (op.target == ParticleTarget::Tracers) {
      t.add(x);
      continue;
    }
    const glm::vec3 w(spread(op.rng, op.vorticity.x, op.vorticitySpread.x),
                      spread(op.rng, op.vorticity.y, op.vorticitySpread.y),
                      spread(op.rng, op.vorticity.z, op.vorticitySpread.z));
    const float core = spread(op.rng, op.core, op.coreSpread);
    v.add(x, w, core, core * core * core, spread(op.rng, op.density, op.densitySpread));
    v.temperature.back() = spread(op.rng, op.temperature, op.temperatureSpread);
    v.fuel.back() = std::clamp(spread(op.rng, op.fuel, op.fuelSpread), 0.0f, 1.0f);
    v.smoke.back() = op.smoke;
  }
}

void ParticleOps::emitJetRing(Op& op, Vortons& v) {
  glm::vec3 e1, e2;
  basis(op.axis, e1, e2);
  const int n = std::max(6, int(std::lround(2.0 * std::numbers::pi * op.radius / op.core)));
  const float arc = float(2.0 * std::numbers::pi * op.radius / n);
  // Slug model: circulation flux U^2 / 2; one ring per core radius of travel sheds dGamma = U * core / 2.
  const float dGamma = 0.5f * op.speed * op.core;
  const float volume = op.core * op.core * op.core;
  const float omega = dGamma * arc / volume;
  const float phase = uniform(op.rng, 0.0f, 1.0f);  // rotates successive rings so they do not stack exactly
  for (int k = 0; k < n; ++k) {
    const float phi = float(2.0 * std::numbers::pi) * (float(k) + phase) / float(n);
    const glm::vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
    const glm::vec3 tangent = glm::cross(op.axis, radial);
    v.add(op.center + op.radius * radial + 0.5f * op.core * op.axis, omega * tangent, op.core, volume,
          op.density);
  }
}

bool ParticleOps::emitsVortons() const {
  for (const Op& op : ops_)
    if (op.kind == Kind::Jet || (op.kind == Kind::Emit && op.target == ParticleTarget::Vortons)) return true;
  return false;
}

void ParticleOps::emitInitial(Vortons& v, Tracers& t) {
  for (std::size_t i = 0; i < ops_.size(); ++i) {
    Op& op = ops_[i];
    if (op.kind != Kind::Emit || op.count <= 0) continue;
    checkBudget(i, "count", double(op.count), v, t);
    emit(op, std::size_t(op.count), v, t);
  }
}

glm::vec3 ParticleOps::wind(ParticleTarget target) const {
  glm::vec3 w(0.0f);
  for (const Op& op : ops_) {
    if (op.kind == Kind::Wind && op.target == target) w += op.velocity;
  }
  return w;
}

void ParticleOps::writeState(ArchiveWriter& out) const {
  out.beginSection("operations");
  out.u64(ops_.size());
  for (const Op& op : ops_) {
    out.f64(op.carry);
    std::ostringstream rng;  // the standard's exact text form of the engine's state
    rng << op.rng;
    out.text(rng.str());
  }
}

void ParticleOps::readState(ArchiveReader& in) {
  in.expectSection("operations");
  const std::uint64_t n = in.u64();
  if (n != ops_.size()) {
    throw InputError(describe(in.file(), "operations",
                              "holds the state of " + std::to_string(n) + " operations, the scene has " +
                                  std::to_string(ops_.size())));
  }
  for (Op& op : ops_) {
    op.carry = in.f64();
    std::istringstream rng(in.text());
    rng >> op.rng;
    if (!rng) throw InputError(describe(in.file(), "operations", "holds an unreadable random stream"));
  }
}

void ParticleOps::apply(double dt, Vortons& v, Tracers& t) {
  const float fdt = float(dt);
  for (float& a : v.age) a += fdt;
  for (float& a : t.age) a += fdt;
  for (std::size_t index = 0; index < ops_.size(); ++index) {
    Op& op = ops_[index];
    switch (op.kind) {
      case Kind::Emit: {
        op.carry += op.rate * dt;
        const double due = std::floor(op.carry + kCarrySlack);
        checkBudget(index, "rate", due, v, t);
        op.carry -= due;
        emit(op, std::size_t(due), v, t);
        break;
      }
      case Kind::Jet: {
        op.carry += op.speed * dt / op.core;  // rings due: one per core radius of travel
        checkBudget(index, "speed", std::floor(op.carry + kCarrySlack) * double(op.ringVortons), v, t);
        while (op.carry >= 1.0 - kCarrySlack) {
          op.carry -= 1.0;
          emitJetRing(op, v);
        }
        break;
      }
      case Kind::KillAge:
        kill(op, v, t, [&](const glm::vec3&, float age) { return age > op.maxAge; });
        break;
      case Kind::KillOutside:
        if (op.target == ParticleTarget::Vortons && op.fadeWidth > 0.0f) fade(op, dt, v);
        kill(op, v, t, [&](const glm::vec3& x, float) {
          return glm::any(glm::lessThan(x, op.boxMin)) || glm::any(glm::greaterThan(x, op.boxMax));
        });
        break;
      case Kind::Wind:
        break;
    }
  }
}

void ParticleOps::fade(const Op& op, double dt, Vortons& v) const {
  for (std::size_t i = 0; i < v.size(); ++i) {
    const glm::vec3 x = v.position[i];
    const glm::vec3 inside = glm::min(x - op.boxMin, op.boxMax - x);
    const float d = std::min({inside.x, inside.y, inside.z});
    if (!(d < op.fadeWidth)) continue;
    const float s = 1.0f - std::max(d, 0.0f) / op.fadeWidth;  // 0 at the sponge's inner edge, 1 at the box
    const float ramp = s * s * (3.0f - 2.0f * s);
    const float keep = float(std::exp(-double(op.fadeRate) * dt * ramp));
    v.vorticity[i] *= keep;
    v.densityExcess[i] *= keep;
  }
}

template <typename Dead>
void ParticleOps::kill(const Op& op, Vortons& v, Tracers& t, Dead&& dead) {
  std::vector<char> flag;
  if (op.target == ParticleTarget::Vortons) {
    flag.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) flag[i] = dead(v.position[i], v.age[i]);
    removeFlagged(v, flag);
  } else {
    flag.resize(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) flag[i] = dead(t.position[i], t.age[i]);
    removeFlagged(t, flag);
  }
}

}  // namespace eddy
