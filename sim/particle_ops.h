// Particle operations: composable steps from the scene's "operations" array, applied every step.
//
//   {"type": "emit", "target": "tracers"|"vortons", "rate": particles/s, "count": emitted once at load,
//    "shape": "sphere"|"box"|"disc", "center": [..], "radius": m (sphere, disc), "size": [..] (box edge
//    lengths), "axis": [..] (disc normal), "template": {"vorticity": [..], "density_excess": ..,
//    "core_radius": .., "temperature": .., "fuel": .., "smoke": ..}, "spread": {same keys but smoke: uniform
//    +- spread per field}}
//   {"type": "heat_source", "center": [..], "radius": m, "axis": [..], "rate": vortons/s, "core_radius": m,
//    "temperature": K above ambient, "temperature_spread": K, "smoke": kg/m^3}
//      hot parcels of fluid emitted from a disc (a hot plate, a plume's source): vortons without vorticity,
//      which the thermal buoyancy lifts
//   {"type": "burner", same keys, with "fuel": mass fraction (required) and "temperature" (default 0)}
//      fuel-laden parcels from a disc: a flame when they are (or are heated) above the ignition temperature
//   {"type": "kill_age", "target": ..., "max_age": s}         removes particles older than max_age
//   {"type": "kill_outside", "target": ..., "min": [..], "max": [..], "fade_width": m, "fade_rate": 1/s}
//      removes particles outside the box (a scene's domain: what leaves it is gone). With fade_width > 0
//      the domain has a sponge layer: vortons within fade_width of a face have their vorticity and density
//      excess decay at fade_rate (default 2/s) times a smoothstep ramp from 0 at the layer's inner edge to 1
//      at the face, so structures leave the domain gradually instead of being cut where they cross it.
//   {"type": "wind", "target": ..., "velocity": [..]}         adds a uniform velocity to the target's
//   advection
//   {"type": "jet", "center": [..], "axis": [..], "radius": R, "speed": U, "core_radius": delta,
//    "density_excess": ..}
//      a round jet by the slug model: the nozzle lip sheds circulation at dGamma/dt = U^2 / 2 as rings of
//      vortons (one ring per core radius of travel), azimuthal vorticity, carrying density as a dye.
// Randomness is seeded (scene seed + operation index), so runs repeat exactly.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "engine/archive.h"
#include "sim/budgets.h"
#include "sim/vortons.h"

namespace eddy {

enum class ParticleTarget { Vortons, Tracers };

class ParticleOps {
 public:
  // Throws InputError naming the file and "operations[i].field". Emission never takes the particles past
  // `budget`: emitInitial and apply throw InputError naming the operation (and the budget) first.
  void load(const nlohmann::json& operations, const std::string& file, std::uint64_t seed,
            const ParticleBudget& budget = {});
  bool empty() const { return ops_.empty(); }
  std::size_t size() const { return ops_.size(); }

  // Whether some operation adds vortons (then energy enters the flow and no energy budget closes).
  bool emitsVortons() const;
  // One-shot emission ("count") at load time.
  void emitInitial(Vortons& v, Tracers& t);
  // The summed wind velocity for a target (m/s).
  glm::vec3 wind(ParticleTarget target) const;
  // After advection: ages everything by dt, emits (rate * dt, carrying fractions between steps), then kills.
  void apply(double dt, Vortons& v, Tracers& t);
  // What the operations carry between steps (each one's fraction of a particle due and its random stream),
  // for checkpoints. readState expects the same operations, loaded from the same scene.
  void writeState(ArchiveWriter& out) const;
  void readState(ArchiveReader& in);

 private:
  enum class Kind { Emit, KillAge, KillOutside, Wind, Jet };
  enum class Shape { Sphere, Box, Disc };
  struct Op {
    Kind kind = Kind::Emit;
    ParticleTarget target = ParticleTarget::Tracers;
    double rate = 0.0, carry = 0.0;
    int count = 0;
    Shape shape = Shape::Sphere;
    glm::vec3 center{0.0f}, size{0.0f}, axis{0, 1, 0}, velocity{0.0f};
    float radius = 0.0f, maxAge = 0.0f;
    glm::vec3 boxMin{0.0f}, boxMax{0.0f};     // kill_outside
    float fadeWidth = 0.0f, fadeRate = 0.0f;  // kill_outside's sponge layer
    // emit template and spread
    glm::vec3 vorticity{0.0f}, vorticitySpread{0.0f};
    float density = 0.0f, densitySpread = 0.0f, core = 0.05f, coreSpread = 0.0f;
    float temperature = 0.0f, temperatureSpread = 0.0f, fuel = 0.0f, fuelSpread = 0.0f, smoke = 0.0f;
    // jet
    float speed = 0.0f;
    std::size_t ringVortons = 0;  // jet: vortons per shed ring
    std::mt19937_64 rng;
  };
  void emit(Op& op, std::size_t n, Vortons& v, Tracers& t);
  // Throws when `n` more particles of op's target would pass the budget; `field` names the cause.
  void checkBudget(std::size_t index, const char* field, double n, const Vortons& v, const Tracers& t) const;
  void emitJetRing(Op& op, Vortons& v);
  // Removes the target's particles for which dead(position, age) holds.
  // kill_outside's sponge: within fadeWidth of the box, vorticity and density excess decay at up to fadeRate.
  void fade(const Op& op, double dt, Vortons& v) const;
  template <typename Dead>
  void kill(const Op& op, Vortons& v, Tracers& t, Dead&& dead);
  glm::vec3 samplePosition(Op& op);

  std::vector<Op> ops_;
  std::string file_;
  ParticleBudget budget_;
};

}  // namespace eddy
