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
#include "geometry/axis/long_axis.h"
#include "geometry/evaluate/mesh_slicer.h"

namespace crownprep::gui::ui {

void heading(const char* text);
void hint(const char* text);
/// A full-width button; disabled when !enabled.
bool wide_button(const char* label, bool enabled = true);
/// Sizes the next widget so that it and its label `label` fill the panel's width exactly (the
/// default width is the window's, which clips the label once a scrollbar appears).
void width_beside_label(const char* label);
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

/// How a preparation is coloured (the Design and Evaluate tools).
enum class ColourMap { None, Thickness, Undercut };
/// "Colour  (o) none  ( ) thickness  ( ) undercut" on one line; `id` keeps two panels' buttons
/// apart.
void colour_map_choice(const char* id, ColourMap& map);

/// A 2-D curve of a section pane (mm in the section plane: u across, v along the axis).
struct SectionCurve {
    std::vector<Eigen::Vector2d> points;
    glm::vec4 color{1.0f};
    float width_px = 2.0f;
    bool closed = false;
};
/// A labelled point of a section pane.
struct SectionMark {
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
    glm::vec4 color{1.0f};
    std::string label;
    bool left = false, below = false;  ///< where the label goes
};
/// A section pane at the bottom left of the view: the curves fitted to the pane with equal scale
/// (the axis vertical), a 1 mm scale bar, the marks and their labels.
void section_pane(const char* title, const std::vector<SectionCurve>& curves,
                  const std::vector<SectionMark>& marks);

/// The plane through `axis` containing the direction `across` (⊥ the axis): where it cuts the
/// mesh, in (u, v) = (along `across`, along the axis) from the axis origin.
std::vector<SectionCurve> axis_section(const geo::MeshSlicer& slicer, const geo::Axis& axis,
                                       const Eigen::Vector3d& across, const glm::vec4& color,
                                       float width_px);
/// A unit direction ⊥ `axis_direction` at `angle_rad` about it, from the scene's +x (or +y).
Eigen::Vector3d across_axis(const Eigen::Vector3d& axis_direction, double angle_rad);

/// A colour legend at the top right of the view: a vertical bar from `hi` (top) to `lo`, with
/// `ticks` labels in `tick_format` ("%+.3f mm"), a title and a note under it. `slot` stacks
/// several legends side by side (0 rightmost).
void color_legend(const char* title, const char* note, float lo, float hi,
                  const std::function<glm::vec3(float)>& color, const char* tick_format,
                  int ticks = 5, int slot = 0);

}  // namespace crownprep::gui::ui
