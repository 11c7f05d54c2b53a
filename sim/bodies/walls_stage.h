// The walls stage (after remesh): moves the kinematic and dynamic bodies over the step, then keeps every
// vorton and tracer on the fluid side of the scene's plane and bodies (sim/bodies/walls.h,
// sim/bodies/body_system.h). A vorton closer than walls.margin core radii to a surface (a tracer: inside a
// solid or behind the plane) is moved along the normal to that distance. Advection cannot take a particle
// far through a wall (the images and the bodies' sources make the normal velocity vanish there); what this
// catches is the Runge-Kutta step's overshoot near a surface, the remesh lattice's nodes inside a solid,
// emission or expansion that puts particles there, and a moving body's sweep.
// Parameters: walls.margin, walls.panel_spacing (read by the World when it builds the bodies), bodies.drag,
// bodies.drag_viscosity.
// Reads: vortons, tracers, density. Writes: vortons (position), tracers (position), the bodies' motion.
// Profiler row: walls.
#pragma once

#include <optional>

#include "engine/parameter_bindings.h"
#include "sim/bodies/body_system.h"
#include "sim/bodies/walls.h"
#include "sim/stage.h"

namespace eddy {

struct WallSettings {
  float margin = 0.5f;        // core radii
  float panelSpacing = 0.0f;  // m; 0 = the vortons' median core radius
  bool drag = true;           // bodies.drag = sphere
  double dragViscosity = 1e-6;
};

class WallsStage final : public Stage {
 public:
  static const ParameterBindings<WallSettings>& bindings();
  const char* name() const override { return "walls"; }
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;
  void setWall(const std::optional<Plane>& wall) { wall_ = wall; }
  void setBodies(BodySystem* bodies) { bodies_ = bodies; }

 private:
  WallSettings settings_;
  BodyMotionSettings motion_;
  std::optional<Plane> wall_;
  BodySystem* bodies_ = nullptr;
};

}  // namespace eddy
