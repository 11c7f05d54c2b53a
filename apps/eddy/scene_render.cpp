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
  s.view = parseRenderView(r.text("view", {"shaded", "mask", "normals", "steps"}, std::string("shaded")), file);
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
  r.finish();
  return s;
}

}  // namespace eddy
