#include "sim/stages/diagnostics_stage.h"

#include <glm/geometric.hpp>

#include "engine/parallel.h"
#include "sim/stages/vorticity_source.h"
#include "sim/thermo/thermo_stages.h"

namespace eddy {

void DiagnosticsStage::configure(const ParameterSet& p) {
  ambientDensity_ = VorticitySource::bindings().read(p).ambientDensity;
  thermo_ = HeatStage::read(p).thermo;
}

void DiagnosticsStage::run(SimState& state, StepContext& context) {
  auto scope = context.profiler.scope("diagnostics");
  StepStats& stats = state.stats;
  stats.diagnostics =
      computeDiagnostics(state.vortons, state.velocity, ambientDensity_, wall_ ? &wall_->point : nullptr);
  stats.liquidVolume = liquidVolume(state.sdf, &state.fluidFraction);
  const float h = state.density.spacing();
  double mass = 0.0;
  for (float d : state.density.values()) mass += d;
  stats.gridMass = mass * double(h) * double(h) * double(h);
  stats.thermo.totals = thermoTotals(state.vortons, thermo_);
  Tracers& t = state.tracers;
  t.density.resize(t.size());
  parallel::forEach(
      0, t.size(), [&](std::size_t i) { t.density[i] = state.density.sample(t.position[i]); }, 4096);
  const Vortons& v = state.vortons;
  state.vorticityMagnitude.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) state.vorticityMagnitude[i] = glm::length(v.vorticity[i]);
}

}  // namespace eddy
