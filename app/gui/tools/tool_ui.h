#pragma once
// What the tool panels share: headings, hints, buttons, a stage's status line, parameter
// sliders from the parameter table (one undo step per drag), and the draggable handles.

#include <Eigen/Core>
#include <glm/glm.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/case/parameters.h"
#include "app/case/stage_id.h"
#include "app/gui/tools/tool.h"

namespace crownprep::gui::ui {

void heading(const char* text);
void hint(const char* text);
/// A full-width button; disabled when !enabled.
bool wide_button(const char* label, bool enabled = true);
/// "Margin: current (0.4 ms)", "running 42 % cutting...", "stale", the error in red.
void stage_line(ToolContext& ctx, app::StageId stage);
/// A slider for parameter `id` (range, unit and format from the table); a drag is one undo step.
/// Returns true when the value changed this frame.
bool parameter_slider(ToolContext& ctx, app::ParamId id);

/// The index of the point of `points` (scene frame) nearest to `cursor` on screen within
/// `radius_px`, or -1.
int nearest_on_screen(const std::vector<Eigen::Vector3d>& points, const glm::dvec2& cursor,
                      const std::function<glm::dvec2(const Eigen::Vector3d&)>& screen_of,
                      double radius_px = 12.0);

inline glm::vec3 to_glm(const Eigen::Vector3d& p) {
    return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

/// Numbered labels of points (scene frame) over the view.
void point_labels(const ToolContext& ctx, const std::vector<Eigen::Vector3d>& points,
                  const glm::vec3& color);

}  // namespace crownprep::gui::ui
