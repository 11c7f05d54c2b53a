// The generated parameter panel: one widget per declared parameter, grouped by the declaration's group, built
// from ParameterSet::specs() alone (in the manner of SPlisHSPlasH: no hand-written slider per field).
//   Real    -> DragScalar (double), clamped to the declared range, logarithmic for wide positive ranges
//   Integer -> InputScalar (int64) with +/- buttons, clamped to the range
//   Bool    -> Checkbox
//   Choice  -> Combo listing the choices by name
//   Vec3    -> DragFloat3, each component clamped to the range
// Every widget's tooltip shows the full name, unit, range and description.
// Must be called between ImGui::NewFrame and ImGui::Render, inside a window.
#pragma once

#include <string>
#include <vector>

#include <imgui.h>
#include <nlohmann/json.hpp>

#include "engine/parameters.h"

namespace eddy {

struct ParameterEdit {
  std::string name;
  nlohmann::json value;  // as ParameterSet::set takes it
};

struct DrawnParameterWidget {
  std::string name;
  ImVec2 min, max;  // screen rectangle of the widget (for tests that click it)
};

struct ParameterPanelResult {
  int widgets = 0;                          // widgets drawn this frame (collapsed groups draw none)
  std::vector<DrawnParameterWidget> drawn;  // in drawing order, one per widget
  std::vector<ParameterEdit> edits;         // values the user changed this frame, already written to `values`
};

// Draws the one widget of `spec` (with its tooltip), labelled by the part of the name after the group.
// Returns true when the user changed it; the validated value is then written into `values` and into `edit`.
bool drawParameterWidget(ParameterSet& values, const ParameterSpec& spec, ParameterEdit& edit);

// Draws every parameter of `values` whose name contains `filter` (empty: all). Edits are validated, written
// into `values` (the UI's copy) and returned, so the caller can forward them to the simulation.
// `first` names a group drawn ahead of the others (the liquid's, in a liquid scene).
ParameterPanelResult drawParameterPanel(ParameterSet& values, const std::string& filter = "",
                                        const std::string& first = "");

}  // namespace eddy
