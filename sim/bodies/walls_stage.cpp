#include "sim/bodies/walls_stage.h"

#include "engine/parallel.h"

namespace eddy {

const ParameterBindings<WallSettings>& WallsStage::bindings() {
  using S = WallSettings;
  static const auto b = ParameterBindings<S>().real(
      "walls.margin", &S::margin, 0.0, 4.0, "core radii",
      "Closest a vorton may come to the scene's wall, in its core radii (tracers: onto the plane).");
  return b;
}

void WallsStage::run(SimState& state, StepContext& context) {
  if (!wall_) return;
  auto scope = context.profiler.scope("walls");
  const Plane& p = *wall_;
  Vortons& v = state.vortons;
  parallel::forEach(
      0, v.size(),
      [&](std::size_t i) {
        const float margin = settings_.margin * v.radius[i];
        const float d = p.distance(v.position[i]);
        if (d < margin) v.position[i] += (margin - d) * p.normal;
      },
      4096);
  pushOut(state.tracers.position, p, 0.0f);
  checkFinite(v.position, "walls", state.stats.step);
}

}  // namespace eddy
