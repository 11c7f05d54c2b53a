// The walls stage (after remesh): keeps every vorton and tracer on the fluid side of the scene's wall
// (sim/bodies/walls.h). A vorton closer than walls.margin core radii (a tracer: behind the plane) is moved
// along the normal to that distance. Advection cannot take a particle far through the wall (the images make
// the normal velocity vanish on it); what this catches is the Runge-Kutta step's overshoot near the plane,
// the remesh lattice's nodes behind it, and emission or expansion that puts particles there.
// Parameters: walls.margin. Reads: vortons, tracers. Writes: vortons (position), tracers (position).
// Profiler row: walls.
#pragma once

#include <optional>

#include "engine/parameter_bindings.h"
#include "sim/bodies/walls.h"
#include "sim/stage.h"

namespace eddy {

struct WallSettings {
  float margin = 0.5f;  // core radii
};

class WallsStage final : public Stage {
 public:
  static const ParameterBindings<WallSettings>& bindings();
  const char* name() const override { return "walls"; }
  void configure(const ParameterSet& p) override { settings_ = bindings().read(p); }
  void run(SimState& state, StepContext& context) override;
  void setWall(const std::optional<Plane>& wall) { wall_ = wall; }

 private:
  WallSettings settings_;
  std::optional<Plane> wall_;
};

}  // namespace eddy
