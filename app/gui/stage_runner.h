#pragma once
// StageRunner: the window's jobs. One slot per stage; each job runs a prepared stage (and makes
// the display data of the meshes it produced) on its own thread with progress and cancellation.
// Starting a stage whose slot is busy cancels the running job and starts the new one: the latest
// wins (slider-driven stages restart as the slider moves); a cancelled job's result is dropped.
// The GUI thread collects finished jobs each frame.

#include <atomic>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/case/plan.h"
#include "app/gui/display_mesh.h"

namespace crownprep::gui {

/// A finished job: the stage output (or why it failed) and the display data of its meshes.
struct FinishedStage {
    app::StageRun run;  ///< what ran (stage, input id); `work` is emptied
    geo::Result<app::StageValue> value = geo::make_error(geo::ErrorCode::Internal, "not run");
    std::vector<std::string> warnings;
    double seconds = 0;
    std::vector<std::pair<std::shared_ptr<const geo::TriMesh>, std::shared_ptr<const DisplayMesh>>>
        display;
    std::string label;  ///< the user-facing name of the job ("Cutting along the margin")
    bool record_undo = false;  ///< a user action: undoable as one step
};

/// Lists the meshes of a stage output (to prepare their display data off the UI thread).
std::vector<std::shared_ptr<const geo::TriMesh>> meshes_of(const app::StageValue& v);

class StageRunner {
  public:
    StageRunner() = default;
    ~StageRunner();
    StageRunner(const StageRunner&) = delete;
    StageRunner& operator=(const StageRunner&) = delete;

    /// Starts `run` (cancelling a job of the same stage). `label` names it in the progress.
    void start(app::StageRun run, std::string label, bool record_undo);
    /// Asks the running job of `stage` to stop (its result is dropped).
    void cancel(app::StageId stage);
    void cancel_all();
    /// Joins every thread (shutdown).
    void join_all();

    bool running(app::StageId stage) const;
    bool any_running() const;
    /// Running, or finished with a result that `collect` has not taken in yet. A script waits
    /// on this: between a job's end and the next frame's collect the plan still lacks its result.
    bool any_pending() const;
    /// Progress in [0, 1] and phase of the running job of `stage`.
    float progress(app::StageId stage) const;
    std::string phase(app::StageId stage) const;
    std::string label(app::StageId stage) const;
    /// The input id of the running job (to tell whether it still computes the current inputs).
    std::optional<app::ContentId> running_input(app::StageId stage) const;

    /// The jobs that finished since the last call (GUI thread), cancelled ones left out.
    std::vector<FinishedStage> collect();

  private:
    struct Job {
        app::StageId stage{};
        app::ContentId input_id = 0;
        std::string label;
        std::atomic<bool> cancel{false};
        std::atomic<bool> done{false};
        std::atomic<float> progress{0.0f};
        std::mutex mutex;
        std::string phase;
        std::optional<FinishedStage> result;
        std::thread thread;
    };
    std::list<std::unique_ptr<Job>> jobs_;
    mutable std::mutex mutex_;
    const Job* active(app::StageId stage) const;
};

}  // namespace crownprep::gui
