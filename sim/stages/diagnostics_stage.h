// The diagnostics stage: the invariants and measures of the step (total vorticity, impulses, kinetic energy
// about the vorticity centroid, enstrophy, mass; liquid volume and grid mass from the grids), the density
// at each tracer, the thermal totals (heat content, fuel, soot), and |omega| per vorton for the renderer's
// overlay. Reads: vortons, velocity, density, sdf, fluidFraction, tracers. Writes: stats.diagnostics,
// stats.liquidVolume, stats.gridMass, stats.thermo.totals, tracers.density, vorticityMagnitude. Profiler row:
// diagnostics.
#pragma once

#include <optional>

#include "sim/bodies/walls.h"
#include "sim/stage.h"
#include "sim/thermo/thermo.h"

namespace eddy {

class DiagnosticsStage final : public Stage {
 public:
  const char* name() const override { return "diagnostics"; }
  void configure(const ParameterSet& p) override;
  void run(SimState& state, StepContext& context) override;
  // The scene's wall: the kinetic energy is then the half-space flow's (sim/diagnostics.h).
  void setWall(const std::optional<Plane>& wall) { wall_ = wall; }

 private:
  float ambientDensity_ = 1000.0f;
  std::optional<Plane> wall_;
  ThermoSettings thermo_;
};

}  // namespace eddy
