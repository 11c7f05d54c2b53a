// Reads a scene's "render" object into RenderSettings (apps wire scene files to the renderer, so neither
// engine nor render needs to know the other's types).
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "render/render_settings.h"

namespace eddy {

// Throws InputError naming the file and field ("render.width") with the allowed range.
RenderSettings readRenderSettings(const nlohmann::json& object, const std::string& file);
RenderView parseRenderView(const std::string& name, const std::string& source);  // shaded|mask|normals|steps

}  // namespace eddy
