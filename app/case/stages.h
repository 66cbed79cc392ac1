#pragma once
// The stage table: one entry per stage (one file each under app/case/stages/), read by the plan
// (dependencies), the pipeline (`crownprep run`), the results files and the window's job runner.
//
// A stage is a pure function of its inputs: `prepare` captures them from the plan (or says why
// the stage cannot run yet), `StageRun::work` computes the output on any thread. The per-stage
// CLI commands call the same typed run_* functions with inputs read from files.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "app/case/plan.h"

namespace crownprep::app {

struct StageDeps {
    std::vector<StageId> upstream;  ///< stages whose outputs it reads
    std::vector<DocPart> parts;     ///< document parts it reads (its parameters are added)
};

struct StageDef {
    StageId id;
    /// What the stage reads for this document (some stages take a file instead of a stage).
    StageDeps (*deps)(const Case& doc);
    /// The window recomputes it on its own when stale and ready (loaders and quick stages).
    bool auto_run = false;
    /// Quick enough to run on the window's UI thread (a few ms): no job, no frame of delay.
    bool inline_run = false;
    /// Captures the inputs. Errors: NotFound (an upstream output or a pick is missing: the
    /// message says what to do first), InvalidInput (a pick or parameter is unusable).
    geo::Result<StageRun> (*prepare)(const Plan& plan);
    /// The stored output's figures for run.json and the window (numbers, no meshes).
    nlohmann::json (*figures)(const Plan& plan);
    /// Writes the stored output's result files into `dir` (atomically each), appending their
    /// names (relative to dir) to `files`. Errors: Io.
    geo::Result<void> (*write)(const Plan& plan, const std::filesystem::path& dir,
                               std::vector<std::string>& files);
    /// Reads the output back from files `write` wrote (reopening a saved case). Errors: Io,
    /// InvalidInput; Unsupported when the stage's output cannot be saved (it is recomputed).
    geo::Result<StageValue> (*read)(const Plan& plan, const std::filesystem::path& dir);
};

const StageDef& stage_def(StageId s);

/// All stages in workflow order.
inline constexpr std::array<StageId, kStageCount> all_stages() {
    std::array<StageId, kStageCount> a{};
    for (std::size_t i = 0; i < kStageCount; ++i) a[i] = static_cast<StageId>(i);
    return a;
}

/// Runs a prepared stage on the calling thread and stores its output (when the plan's inputs
/// are still those the run captured). Returns the run's error, if any.
geo::Result<void> run_and_store(Plan& plan, StageRun run, const geo::Progress& progress = {});

// The per-stage entries (app/case/stages/*.cpp).
const StageDef& scan_stage();
const StageDef& cbct_stage();
const StageDef& ct_tooth_stage();
const StageDef& margin_stage();
const StageDef& scan_crown_stage();
const StageDef& registration_stage();
const StageDef& fusion_stage();
const StageDef& axis_stage();
const StageDef& clinical_crown_stage();
const StageDef& preparation_stage();
const StageDef& evaluation_stage();
const StageDef& laser_path_stage();
const StageDef& ablation_stage();

}  // namespace crownprep::app
