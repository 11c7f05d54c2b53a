#include "sim/bodies/walls_stage.h"

#include "engine/parallel.h"
#include "sim/stages/vorticity_source.h"

namespace eddy {

namespace {
const Choices<bool>& dragModels() {
  static const Choices<bool> table("bodies.drag", {{"none", false}, {"sphere", true}});
  return table;
}
}  // namespace

const ParameterBindings<WallSettings>& WallsStage::bindings() {
  using S = WallSettings;
  static const auto b =
      ParameterBindings<S>()
          .real("walls.margin", &S::margin, 0.0, 4.0, "core radii",
                "Closest a vorton may come to a wall or body, in its core radii (tracers: onto the surface).")
          .real("walls.panel_spacing", &S::panelSpacing, 0.0, 10.0, "m",
                "Spacing of the no-through collocation points on the bodies' surfaces; 0 takes the vortons' "
                "median core radius (coarsened for a body that would need more than 3000 points). Read when "
                "the scene loads.")
          .choice("bodies.drag", &S::drag, dragModels(),
                  "Drag on dynamic bodies: sphere = the standard drag curve of the body's volume-equivalent "
                  "sphere against its velocity through the flow (the free-slip fluid makes none of its own; "
                  "docs/bodies.md); none = inviscid.")
          .real("bodies.drag_viscosity", &S::dragViscosity, 1e-8, 1.0, "m^2/s",
                "Kinematic viscosity of the drag's Reynolds number (water 1e-6, air 1.5e-5); the vortons' "
                "fluid.viscosity is a numerical one and is not used.");
  return b;
}

void WallsStage::configure(const ParameterSet& p) {
  settings_ = bindings().read(p);
  const VorticitySettings v = VorticitySource::bindings().read(p);
  motion_.gravity = v.gravity;
  motion_.ambientDensity = v.ambientDensity;
  motion_.drag = settings_.drag;
  motion_.dragViscosity = settings_.dragViscosity;
}

void WallsStage::run(SimState& state, StepContext& context) {
  const bool bodies = bodies_ && !bodies_->empty();
  if (!wall_ && !bodies) return;
  auto scope = context.profiler.scope("walls");
  Vortons& v = state.vortons;
  if (bodies && context.dt > 0.0) bodies_->advance(context.dt, motion_, state.density, state.stats.time);
  if (wall_) {
    const Plane& p = *wall_;
    parallel::forEach(
        0, v.size(),
        [&](std::size_t i) {
          const float margin = settings_.margin * v.radius[i];
          const float d = p.distance(v.position[i]);
          if (d < margin) v.position[i] += (margin - d) * p.normal;
        },
        4096);
    pushOut(state.tracers.position, p, 0.0f);
  }
  if (bodies) {
    bodies_->pushOut(v.position, settings_.margin, v.radius);
    // Tracers onto the surface, a thousandth of the panel spacing out, so that rounding leaves none inside.
    const float onto = 1e-3f * bodies_->spacing();
    bodies_->pushOut(state.tracers.position, onto);
  }
  checkFinite(v.position, "walls", state.stats.step);
}

}  // namespace eddy
