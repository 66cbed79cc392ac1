#pragma once
// The window's side of the plan: its outputs shown as scene objects (rebuilt when an output's
// revision changes), its stale stages recomputed by themselves where that is cheap or was asked
// for before, finished jobs stored, edits made undoable, the case saved and reopened. GL-free:
// tests drive it without a window.

#include <filesystem>
#include <functional>
#include <string>

#include "app/gui/app_state.h"

namespace crownprep::gui {

class ToolSet;
class ToolContext;

/// Makes the scene objects match the plan's outputs: objects of outputs that changed are
/// rebuilt, objects of cleared outputs removed, CT-frame objects placed by the registration (or
/// by `ct_placement` while an animation shows an intermediate one).
void sync_scene(AppState& state, const Eigen::Isometry3d* ct_placement = nullptr);

/// Stores finished jobs (when their inputs are still current; a user action as one undoable
/// step), then starts the stale stages that follow by themselves. Tools hear of stored outputs.
void drive_plan(AppState& state, ToolSet& tools, ToolContext& ctx);

/// Brings every stale stage up to date, in workflow order, as `crownprep run` does: drive_plan
/// then starts each stage once everything it reads is current, until no stage is stale (the log
/// says so) or one fails or lacks an input (the log names the stage and why). Stages whose last
/// run failed are tried again.
void run_whole_plan(AppState& state);

/// Runs `stage` because the user asked. Inline stages run now, others start a job.
/// Errors: the stage's prepare error.
geo::Result<void> run_stage_now(AppState& state, app::StageId stage, const std::string& label);

/// An undoable document edit.
void edit_document(AppState& state, const std::string& label,
                   const std::function<void(app::Case&)>& change);

/// Replaces the scene and the plan with an opened case (its saved results included).
void adopt_plan(AppState& state, app::Plan plan, const std::filesystem::path& case_file);

/// Writes the case and its results (Save: `file` = the case file). The view (camera, tool,
/// visibility) is written into the case first. Errors: as app::save_plan.
geo::Result<void> save_case_file(AppState& state, const std::filesystem::path& file);

/// Undo / redo one step; the log says which. Returns false when there was none.
bool undo(AppState& state);
bool redo(AppState& state);

/// The stage of the plan whose status the PLAN panel shows, as one word.
const char* stage_status(const AppState& state, app::StageId s);

/// Where the recovery copy of `case_file`'s document lives ($XDG_CACHE_HOME or ~/.cache, then
/// crownprep/recovery/<hash>.json).
std::filesystem::path recovery_file(const std::filesystem::path& case_file);
/// Writes the document to its recovery file (autosave). Errors: Io.
geo::Result<void> write_recovery(const AppState& state);
void remove_recovery(const std::filesystem::path& case_file);

}  // namespace crownprep::gui
