#include "apps/eddy-demo/parameter_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "engine/error.h"

namespace eddy {
namespace {

std::string rangeText(const ParameterSpec& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%g, %g]%s%s", s.minimum, s.maximum, s.unit.empty() ? "" : " ",
                s.unit.c_str());
  return buf;
}

void tooltip(const ParameterSpec& s) {
  if (!ImGui::IsItemHovered()) return;
  ImGui::BeginTooltip();
  ImGui::Text("%s  (%s)", s.name.c_str(), toString(s.type).c_str());
  switch (s.type) {
    case ParameterType::Real:
    case ParameterType::Integer:
    case ParameterType::Vec3:
      ImGui::Text("range %s", rangeText(s).c_str());
      break;
    case ParameterType::Choice: {
      std::string c;
      for (const auto& x : s.choices) c += (c.empty() ? "" : " | ") + x;
      ImGui::Text("one of: %s", c.c_str());
      break;
    }
    case ParameterType::Bool:
      break;
  }
  ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.0f);
  ImGui::TextUnformatted(s.description.c_str());
  ImGui::PopTextWrapPos();
  ImGui::TextDisabled("Ctrl+click or double-click a drag field to type a value.");
  ImGui::EndTooltip();
}

// Drag speed per pixel: a few hundred pixels cross a bounded range; unbounded-looking ranges move by ~1% of
// the value so large and small values both stay controllable.
double dragSpeed(const ParameterSpec& s, double value) {
  const double span = s.maximum - s.minimum;
  if (span > 0 && span <= 1e3) return span / 600.0;
  return std::max(std::abs(value) * 0.01, 1e-4);
}

// Logarithmic drags suit positive ranges spanning several decades (dt, tolerances, densities).
bool logarithmic(const ParameterSpec& s) {
  return s.minimum > 0 && s.maximum / s.minimum >= 1e3;
}

std::string shortLabel(const ParameterSpec& s) {
  const auto dot = s.name.find('.');
  return dot == std::string::npos ? s.name : s.name.substr(dot + 1);
}

// Draws one widget; returns true and fills `edit` when the user changed it.
bool drawRawWidget(ParameterSet& values, const ParameterSpec& s, ParameterEdit& edit) {
  const std::string label = shortLabel(s);
  edit.name = s.name;
  switch (s.type) {
    case ParameterType::Real: {
      double v = values.real(s.name);
      const double lo = s.minimum, hi = s.maximum;
      ImGuiSliderFlags flags = ImGuiSliderFlags_AlwaysClamp;
      if (logarithmic(s)) flags |= ImGuiSliderFlags_Logarithmic;
      if (!ImGui::DragScalar(label.c_str(), ImGuiDataType_Double, &v, float(dragSpeed(s, v)), &lo, &hi,
                             "%.6g", flags))
        return false;
      edit.value = std::clamp(v, lo, hi);
      return true;
    }
    case ParameterType::Integer: {
      std::int64_t v = values.integer(s.name);
      const std::int64_t step = 1, fast = 10;
      if (!ImGui::InputScalar(label.c_str(), ImGuiDataType_S64, &v, &step, &fast, "%lld")) return false;
      edit.value = std::clamp<std::int64_t>(v, std::int64_t(s.minimum), std::int64_t(s.maximum));
      return true;
    }
    case ParameterType::Bool: {
      bool v = values.flag(s.name);
      if (!ImGui::Checkbox(label.c_str(), &v)) return false;
      edit.value = v;
      return true;
    }
    case ParameterType::Choice: {
      const std::string current = values.choice(s.name);
      bool changed = false;
      if (ImGui::BeginCombo(label.c_str(), current.c_str())) {
        for (const std::string& c : s.choices) {
          const bool selected = c == current;
          if (ImGui::Selectable(c.c_str(), selected) && !selected) {
            edit.value = c;
            changed = true;
          }
          if (selected) ImGui::SetItemDefaultFocus();
        }
        ImGui::EndCombo();
      }
      return changed;
    }
    case ParameterType::Vec3: {
      const glm::vec3 g = values.vec3(s.name);
      float v[3] = {g.x, g.y, g.z};
      const float speed = float(dragSpeed(s, std::max({std::abs(g.x), std::abs(g.y), std::abs(g.z)})));
      if (!ImGui::DragFloat3(label.c_str(), v, speed, float(s.minimum), float(s.maximum), "%.4g",
                             ImGuiSliderFlags_AlwaysClamp))
        return false;
      for (float& c : v) c = std::clamp(c, float(s.minimum), float(s.maximum));
      edit.value = {v[0], v[1], v[2]};
      return true;
    }
  }
  return false;
}

}  // namespace

bool drawParameterWidget(ParameterSet& values, const ParameterSpec& spec, ParameterEdit& edit) {
  const bool changed = drawRawWidget(values, spec, edit);
  tooltip(spec);
  if (!changed) return false;
  try {
    values.set(spec.name, edit.value, "demo");
    return true;
  } catch (const InputError&) {
    return false;  // clamping keeps values in range; a rejected value leaves the old one in place
  }
}

ParameterPanelResult drawParameterPanel(ParameterSet& values, const std::string& filter,
                                        const std::string& first) {
  ParameterPanelResult result;
  // Groups in first-declared order (`first` ahead of them); within a group, declaration order.
  std::vector<std::string> groups;
  for (const auto& s : values.specs())
    if (std::find(groups.begin(), groups.end(), s.group) == groups.end()) groups.push_back(s.group);
  const auto at = std::find(groups.begin(), groups.end(), first);
  if (at != groups.end()) std::rotate(groups.begin(), at, at + 1);

  for (const std::string& group : groups) {
    bool any = false;
    for (const auto& s : values.specs())
      any = any || (s.group == group && s.name.find(filter) != std::string::npos);
    if (!any) continue;
    ImGui::PushID(group.c_str());
    if (ImGui::CollapsingHeader(group.c_str(), ImGuiTreeNodeFlags_DefaultOpen)) {
      for (const auto& s : values.specs()) {
        if (s.group != group || s.name.find(filter) == std::string::npos) continue;
        ImGui::PushID(s.name.c_str());
        ParameterEdit edit;
        const bool changed = drawRawWidget(values, s, edit);
        result.drawn.push_back({s.name, ImGui::GetItemRectMin(), ImGui::GetItemRectMax()});
        ++result.widgets;
        tooltip(s);
        if (changed) {
          try {
            values.set(s.name, edit.value, "demo");
            result.edits.push_back(std::move(edit));
          } catch (const InputError&) {
            // Clamping keeps values in range; a rejected value simply leaves the old one in place.
          }
        }
        ImGui::PopID();
      }
    }
    ImGui::PopID();
  }
  return result;
}

}  // namespace eddy
