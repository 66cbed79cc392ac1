#pragma once
// The window's panels. Each is immediate-mode: it reads and edits AppState and queues commands;
// the viewer runs them after ImGui::Render().

#include "app/gui/app_state.h"

namespace crownprep::gui {

/// Layout metrics, scaled with the font (1600×1000 reference).
struct PanelLayout {
    float scale = 1.0f;
    float sidebar_width = 360.0f;
    float plan_width = 400.0f;  ///< the PLAN panel (right column), unscaled
    float status_height = 32.0f;
};

void sidebar_panel(AppState& state, const PanelLayout& layout);   ///< open, scene, view, section, screenshot
void status_bar(AppState& state, const PanelLayout& layout);
void log_panel(AppState& state, const PanelLayout& layout);
void progress_overlay(AppState& state, const PanelLayout& layout);
class ToolSet;
class ToolContext;
/// The PLAN panel (right column): the tools, the active tool's panel, the stages' status.
void plan_panel(AppState& state, ToolSet& tools, ToolContext& ctx, const PanelLayout& layout);
/// The dialog asking whether to save before closing; returns the choice once made.
enum class CloseChoice { Undecided, Save, Discard, Cancel };
CloseChoice close_dialog(AppState& state, bool open_now);
/// The banner offering a recovered document after a crash; returns true when the user chose.
enum class RecoveryChoice { Undecided, Restore, Discard };
RecoveryChoice recovery_banner(const std::string& what, const PanelLayout& layout);

/// The calm dark theme (slate, rounded, teal accent) and the nicer font when it is installed.
void apply_theme(float scale);

}  // namespace crownprep::gui
