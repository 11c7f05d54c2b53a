#include "render/render_parameters.h"

#include "engine/error.h"

namespace eddy {

namespace {

constexpr const char* kPrefix = "render.";

const Choices<RenderView>& views() {
  static const Choices<RenderView> t("render.view", {{"shaded", RenderView::Shaded},
                                                     {"mask", RenderView::Mask},
                                                     {"normals", RenderView::Normals},
                                                     {"steps", RenderView::Steps}});
  return t;
}
const Choices<NormalFilter>& normalFilters() {
  static const Choices<NormalFilter> t(
      "render.normal_filter", {{"trilinear", NormalFilter::Trilinear}, {"tricubic", NormalFilter::Tricubic}});
  return t;
}
const Choices<SliceField>& sliceFields() {
  static const Choices<SliceField> t("render.slice", {{"off", SliceField::Off},
                                                      {"density", SliceField::Density},
                                                      {"sdf", SliceField::Sdf},
                                                      {"temperature", SliceField::Temperature},
                                                      {"smoke", SliceField::Smoke},
                                                      {"flame", SliceField::Flame}});
  return t;
}
const Choices<int>& axes() {
  static const Choices<int> t("render.slice_axis", {{"x", 0}, {"y", 1}, {"z", 2}});
  return t;
}

}  // namespace

const ParameterBindings<RenderSettings>& renderBindings() {
  using S = RenderSettings;
  static const auto b =
      ParameterBindings<S>()
          .integer("render.width", &S::width, 1, 16384, "px", "Frame width.")
          .integer("render.height", &S::height, 1, 16384, "px", "Frame height.")
          .choice("render.view", &S::view, views(),
                  "shaded (the picture), mask (liquid coverage), normals (surface normal as colour) or steps "
                  "(heat map of the march's cost).")
          // Liquid optics.
          .vec3("render.liquid_color", &S::liquidColor, 1e-3, 1.0, "",
                "Linear RGB that survives 1/absorption of path inside the liquid (Beer-Lambert).")
          .real("render.absorption", &S::absorption, 0.0, 1e4, "1/m", "Absorption of the liquid; 0 is clear.")
          .real("render.refractive_index", &S::refractiveIndex, 1.0, 3.0, "", "Liquid over air (water 1.33).")
          .flag("render.refraction", &S::refraction,
                "March the refracted ray through the liquid; off: an opaque diffuse body.")
          .real("render.diffuse", &S::diffuse, 0.0, 1.0, "", "Weight of the Lambert body colour.")
          .real("render.shininess", &S::shininess, 1.0, 4096.0, "",
                "Blinn-Phong exponent of the sun highlight.")
          // Environment.
          .real("render.ground_height", &S::groundHeight, -1e4, 1e4, "m", "Height (y) of the ground plane.")
          .real("render.checker_size", &S::checkerSize, 1e-4, 1e4, "m", "Edge of a ground checker square.")
          .vec3("render.ground_color_a", &S::groundColorA, 0.0, 1.0, "", "Linear RGB of the light checkers.")
          .vec3("render.ground_color_b", &S::groundColorB, 0.0, 1.0, "", "Linear RGB of the dark checkers.")
          .flag("render.ground_shadow", &S::groundShadow,
                "Soft shadow of the liquid on the ground (a march).")
          .vec3("render.sun_direction", &S::sunDirection, -1.0, 1.0, "", "Towards the sun (normalised).")
          .vec3("render.sun_color", &S::sunColor, 0.0, 100.0, "", "Linear radiance of the sun.")
          .vec3("render.sky_zenith", &S::skyZenith, 0.0, 10.0, "", "Linear RGB of the sky straight up.")
          .vec3("render.sky_horizon", &S::skyHorizon, 0.0, 10.0, "", "Linear RGB of the sky at the horizon.")
          .flag("render.bodies", &S::bodies,
                "Draw the scene's solid bodies (up to 16, not planes) with their shadows; off: hidden.")
          // Volumes (smoke and fire).
          .flag("render.volumes", &S::volumes,
                "Draw the frame's smoke and fire fields (marched with the liquid); off: the surface only.")
          .real("render.smoke_extinction", &S::smokeExtinction, 0.0, 1e7, "m^2/kg",
                "Extinction per unit smoke concentration (sigma_t = this * smoke); soot ~8700.")
          .real("render.smoke_albedo", &S::smokeAlbedo, 0.0, 1.0, "",
                "Single-scattering albedo of smoke; 0 absorbs only (black smoke).")
          .vec3("render.smoke_color", &S::smokeColor, 0.0, 1.0, "",
                "Linear RGB multiplying the smoke's albedo per channel.")
          .real("render.smoke_anisotropy", &S::smokeAnisotropy, -0.95, 0.95, "",
                "Henyey-Greenstein g of sunlight scattered by smoke; 0 isotropic, > 0 forward.")
          .real("render.volume_step", &S::volumeStep, 0.05, 16.0, "cells",
                "Step of the volume march along a ray, in grid cells.")
          .integer("render.max_volume_steps", &S::maxVolumeSteps, 1, 4096, "steps",
                   "Step cap of a ray's volume march (longer paths take longer steps).")
          .real("render.fire_intensity", &S::fireIntensity, 0.0, 1e6, "1/m",
                "Emitted radiance per metre of hot path at T = visible + scale (sun-lit scene's units).")
          .real("render.fire_visible_temperature", &S::fireVisibleTemperature, 0.0, 1e5, "K",
                "Absolute temperature below which nothing glows (Draper point 798 K).")
          .real("render.fire_temperature_scale", &S::fireTemperatureScale, 1e-3, 1e5, "K",
                "Temperature excess over the visible one where the emission law gives 1.")
          .real("render.fire_exponent", &S::fireExponent, 0.0, 16.0, "",
                "Emission grows as (excess / scale)^exponent (4: Stefan-Boltzmann-like).")
          .real("render.fire_flame_weight", &S::fireFlameWeight, 0.0, 1.0, "",
                "How much the flame grid gates emission; 0 ignores it, 1 only burning regions glow.")
          .real("render.fire_flame_reference", &S::fireFlameReference, 1e-6, 1e12, "W/m^3",
                "Heat release rate where the flame weight saturates.")
          // Output and cost.
          .real("render.exposure", &S::exposure, 1e-3, 100.0, "", "Multiplies radiance before tone mapping.")
          .integer("render.max_steps", &S::maxSteps, 1, 4096, "steps",
                   "Sphere-tracing step cap of a primary ray (a capped ray counts as a miss).")
          .integer("render.max_inside_steps", &S::maxInsideSteps, 1, 4096, "steps",
                   "Step cap of the refracted march inside the liquid.")
          .integer("render.shadow_steps", &S::shadowSteps, 1, 4096, "steps",
                   "Step cap of the ground shadow march.")
          .real("render.hit_epsilon", &S::hitEpsilon, 1e-3, 1.0, "cells",
                "A ray hits when the sampled distance is below this many grid cells.")
          .choice("render.normal_filter", &S::normalFilter, normalFilters(),
                  "Normals from the SDF's lattice gradients: tricubic (smooth) or trilinear (1 fetch).")
          .real(
              "render.lipschitz", &S::lipschitz, 0.0, 100.0, "",
              "Bound on |grad sdf| of the sampled field (each step is distance / lipschitz); 0 measures it.")
          // Debug overlays.
          .flag("render.show_vortons", &S::showVortons, "Vortons as points coloured by |omega|.")
          .real("render.vorton_point_size", &S::vortonPointSize, 1.0, 64.0, "px", "Size of a vorton point.")
          .real("render.vorton_omega_max", &S::vortonOmegaMax, 0.0, 1e9, "1/s",
                "|omega| at the top of the colour map; 0 = the frame's maximum.")
          .flag("render.show_tracers", &S::showTracers, "Tracers as points.")
          .real("render.tracer_point_size", &S::tracerPointSize, 1.0, 64.0, "px", "Size of a tracer point.")
          .vec3("render.tracer_color", &S::tracerColor, 0.0, 1.0, "", "Linear RGB of the tracers.")
          .choice("render.slice", &S::slice, sliceFields(),
                  "An axis-aligned slice through the density, signed distance, temperature (K above "
                  "ambient), smoke "
                  "or flame field, colour mapped.")
          .choice("render.slice_axis", &S::sliceAxis, axes(), "Normal of the slice plane.")
          .real("render.slice_position", &S::slicePosition, 0.0, 1.0, "",
                "Where along the slice axis, as a fraction of the grid's extent.")
          .real("render.slice_min", &S::sliceMin, -1e30, 1e30, "",
                "Low end of the slice's colour map; slice_min = slice_max = 0: automatic.")
          .real("render.slice_max", &S::sliceMax, -1e30, 1e30, "", "High end of the slice's colour map.")
          .flag("render.show_color_bar", &S::showColorBar,
                "The slice's colour map as a bar at the right edge.")
          .flag("render.show_velocity", &S::showVelocity, "Velocity arrows on the slice plane.")
          .flag("render.show_body_velocity", &S::showBodyVelocity,
                "With show_velocity: arrows for each body's velocity and angular velocity.")
          .integer("render.velocity_stride", &S::velocityStride, 1, 64, "points",
                   "Lattice points between velocity arrows.")
          .real("render.velocity_scale", &S::velocityScale, 1e-6, 1e6, "m per m/s",
                "Arrow length per unit of speed.")
          .flag("render.show_bounds", &S::showBounds, "The grid's box as lines.")
          .vec3("render.bounds_color", &S::boundsColor, 0.0, 1.0, "", "Linear RGB of the box lines.");
  return b;
}

ParameterSet renderParameters() {
  ParameterSet p;
  renderBindings().declare(p);
  return p;
}

void setRenderParameters(ParameterSet& p, const nlohmann::json& object, const std::string& file) {
  if (!object.is_object())
    throw InputError(describe(file, "render", "expected an object of render settings"));
  for (const auto& [key, value] : object.items()) {
    const std::string name = kPrefix + key;
    if (!p.has(name)) {
      std::string known;
      for (const ParameterSpec& s : p.specs()) known += (known.empty() ? "" : ", ") + s.name.substr(7);
      throw InputError(describe(file, name, "unknown render setting; known: " + known));
    }
    try {
      p.set(name, value, "");
    } catch (const InputError& e) {
      std::string msg = e.what();
      const std::string prefix = "field '" + name + "': ";
      if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
      throw InputError(describe(file, name, msg));
    }
  }
}

nlohmann::json renderObject(const ParameterSet& p) {
  nlohmann::json out = nlohmann::json::object();
  const nlohmann::json all = p.toJson();
  for (const auto& [name, value] : all.items())
    if (name.rfind(kPrefix, 0) == 0) out[name.substr(7)] = value;
  return out;
}

RenderSettings readRenderSettings(const nlohmann::json& object, const std::string& file) {
  ParameterSet p = renderParameters();
  setRenderParameters(p, object, file);
  return renderBindings().read(p);
}

}  // namespace eddy
