#include "apps/eddy/scene_render.h"

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/scene.h"

namespace eddy {

RenderView parseRenderView(const std::string& name, const std::string& source) {
  if (name == "shaded") return RenderView::Shaded;
  if (name == "mask") return RenderView::Mask;
  if (name == "normals") return RenderView::Normals;
  if (name == "steps") return RenderView::Steps;
  throw InputError(describe(source, "view", "'" + name + "' is not one of: shaded, mask, normals, steps"));
}

RenderSettings readRenderSettings(const nlohmann::json& object, const std::string& file) {
  RenderSettings s;
  FieldReader r(object, file, "render");
  s.width = r.integer("width", 1, 16384, s.width);
  s.height = r.integer("height", 1, 16384, s.height);
  s.view =
      parseRenderView(r.text("view", {"shaded", "mask", "normals", "steps"}, std::string("shaded")), file);
  s.liquidColor = r.vec3("liquid_color", 1e-3, 1.0, s.liquidColor);
  s.absorption = float(r.number("absorption", 0.0, 1e4, s.absorption, "1/m"));
  s.refractiveIndex = float(r.number("refractive_index", 1.0, 3.0, s.refractiveIndex));
  s.refraction = r.boolean("refraction", s.refraction);
  s.diffuse = float(r.number("diffuse", 0.0, 1.0, s.diffuse));
  s.groundHeight = float(r.number("ground_height", -1e4, 1e4, s.groundHeight, "m"));
  s.checkerSize = float(r.number("checker_size", 1e-4, 1e4, s.checkerSize, "m"));
  s.groundShadow = r.boolean("ground_shadow", s.groundShadow);
  s.sunDirection = r.vec3("sun_direction", -1.0, 1.0, s.sunDirection);
  s.exposure = float(r.number("exposure", 1e-3, 100.0, s.exposure));
  s.maxSteps = r.integer("max_steps", 1, 4096, s.maxSteps);
  s.normalFilter = r.text("normal_filter", {"trilinear", "tricubic"}, std::string("tricubic")) == "trilinear"
                       ? NormalFilter::Trilinear
                       : NormalFilter::Tricubic;
  s.lipschitz = float(r.number("lipschitz", 0.0, 100.0, s.lipschitz));

  // Debug overlays (render/render_settings.h has what each draws).
  s.showVortons = r.boolean("show_vortons", s.showVortons);
  s.vortonPointSize = float(r.number("vorton_point_size", 1.0, 64.0, s.vortonPointSize, "px"));
  s.vortonOmegaMax = float(r.number("vorton_omega_max", 0.0, 1e9, s.vortonOmegaMax, "1/s"));
  s.showTracers = r.boolean("show_tracers", s.showTracers);
  s.tracerPointSize = float(r.number("tracer_point_size", 1.0, 64.0, s.tracerPointSize, "px"));
  const std::string slice = r.text("slice", {"off", "density", "sdf"}, std::string("off"));
  s.slice = slice == "density" ? SliceField::Density : slice == "sdf" ? SliceField::Sdf : SliceField::Off;
  const std::string axis = r.text("slice_axis", {"x", "y", "z"}, std::string("z"));
  s.sliceAxis = axis == "x" ? 0 : axis == "y" ? 1 : 2;
  s.slicePosition = float(r.number("slice_position", 0.0, 1.0, s.slicePosition));
  s.sliceMin = float(r.number("slice_min", -1e30, 1e30, s.sliceMin));
  s.sliceMax = float(r.number("slice_max", -1e30, 1e30, s.sliceMax));
  s.showColorBar = r.boolean("show_color_bar", s.showColorBar);
  s.showVelocity = r.boolean("show_velocity", s.showVelocity);
  s.velocityStride = r.integer("velocity_stride", 1, 64, s.velocityStride);
  s.velocityScale = float(r.number("velocity_scale", 1e-6, 1e6, s.velocityScale, "m per m/s"));
  s.showBounds = r.boolean("show_bounds", s.showBounds);
  r.finish();
  return s;
}

}  // namespace eddy
