#pragma once
// The window's panels. Each is immediate-mode: it reads and edits AppState and queues commands;
// the viewer runs them after ImGui::Render().

#include "app/gui/app_state.h"

namespace crownprep::gui {

/// Layout metrics, scaled with the font (1600×1000 reference).
struct PanelLayout {
    float scale = 1.0f;
    float sidebar_width = 360.0f;
    float status_height = 32.0f;
};

void sidebar_panel(AppState& state, const PanelLayout& layout);   ///< open, scene, view, section, screenshot
void status_bar(AppState& state, const PanelLayout& layout);
void log_panel(AppState& state, const PanelLayout& layout);
void progress_overlay(AppState& state, const PanelLayout& layout);
/// The planning tools (right column): CBCT, registration, margin, axis.
void workflow_panel(AppState& state, const PanelLayout& layout);
/// The three CBCT slice panes with contour overlays (bottom strip) when a CBCT is loaded.
void slice_panes(AppState& state, const PanelLayout& layout);
/// Numbers on registration points and the deviation legend, drawn over the 3-D view.
void view_overlay(AppState& state, const PanelLayout& layout);

/// The calm dark theme (slate, rounded, teal accent) and the nicer font when it is installed.
void apply_theme(float scale);

}  // namespace crownprep::gui
