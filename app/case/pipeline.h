#pragma once
// The headless pipeline: run a plan's stages in order (what `crownprep run` does and what the
// tests replay), and save / reopen a plan's results as files beside its case.
//
// Results folder: one file set per stage (ct_tooth.stl, margin.json, ...) and run.json, which
// says per stage its status, seconds, figures, the files it wrote and the content id of the inputs
// it was computed from; reopening stores each output under that id, so a result whose inputs did
// not change is current again and the others show as stale.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/case/plan.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"

namespace crownprep::app {

enum class StageStatus {
    Done,     ///< computed in this run
    Current,  ///< already there and not stale
    Skipped,  ///< could not run: an input or pick is missing (message says which)
    Failed,   ///< ran and failed (message says why)
};
const char* to_string(StageStatus s);

struct StageReport {
    StageId stage{};
    StageStatus status = StageStatus::Skipped;
    double seconds = 0;
    std::string message;  ///< why it was skipped or failed
    std::vector<std::string> warnings;
};

struct PipelineOptions {
    /// Last stage to run (inclusive); unset: every stage.
    std::optional<StageId> until;
    /// Recompute stages even when their output is current.
    bool force = false;
    /// Called before each stage runs (for progress lines).
    std::function<void(StageId)> on_stage;
};

/// Runs every stale stage up to `until` in workflow order and stores the outputs in `plan`.
/// Stages that cannot run are reported as skipped (and so are the stages after them that need
/// their outputs); a failure is reported and the stages after it that need it are skipped.
std::vector<StageReport> run_pipeline(Plan& plan, const PipelineOptions& options,
                                      const geo::Progress& progress = {});

/// run.json's contents for `plan` (and the reports of the run that made it, if any).
nlohmann::json results_manifest(const Plan& plan, const std::vector<StageReport>& reports,
                                const std::vector<std::vector<std::string>>& files);

/// Writes every stored output's files and run.json into `dir`, as a whole: into a sibling
/// temporary folder first, then swapped into place, so a crash leaves the old results or the new
/// ones, never a mixture. `dir` must not exist, be empty, or hold an earlier run.json.
/// Errors: Io, InvalidInput (dir is a non-empty folder of something else).
[[nodiscard]] geo::Result<void> write_results(const Plan& plan, const std::filesystem::path& dir,
                                              const std::vector<StageReport>& reports = {});

/// Reads the results `write_results` wrote and stores each output in `plan` under the inputs id
/// it was computed from. Outputs that cannot be read are skipped (listed in `warnings`); inputs
/// (scan, CBCT) are not saved and are read again by their stages.
/// Errors: Io (no run.json), InvalidInput (not a results manifest).
[[nodiscard]] geo::Result<void> read_results(Plan& plan, const std::filesystem::path& dir,
                                             std::vector<std::string>* warnings = nullptr);

/// Saves a case and its results together: the results into case.outputs.dir (write_results),
/// then the case file atomically. Errors: as write_results, save_case.
[[nodiscard]] geo::Result<void> save_plan(const Plan& plan, const std::filesystem::path& case_file);

/// Opens a case and reads its saved results if there are any. Errors: as load_case.
[[nodiscard]] geo::Result<Plan> open_plan(const std::filesystem::path& case_file,
                                          std::vector<std::string>* warnings = nullptr);

}  // namespace crownprep::app
