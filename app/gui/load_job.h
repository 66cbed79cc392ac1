#pragma once
// LoadJob: runs one long operation (reading meshes, building BVHs, generating the sample) on a
// worker thread with atomic progress and a cancel flag, so the window never freezes. The GUI
// thread polls it each frame and adopts the result; on error it keeps the last good scene.

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <glm/glm.hpp>
#include <Eigen/Geometry>

#include "app/case/plan.h"
#include "app/gui/display_mesh.h"
#include "geometry/core/mesh.h"
#include "geometry/volume/volume.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/spatial/bvh.h"
#include "render/mesh_renderable.h"

namespace crownprep::gui {

/// A mesh read and prepared off the GUI thread: BVH built, GPU arrays computed.
struct LoadedObject {
    std::string name;
    std::filesystem::path source;
    std::shared_ptr<const geo::TriMesh> mesh;
    std::shared_ptr<const DisplayMesh> display;
    glm::vec3 color{0.929f, 0.902f, 0.839f};  ///< sRGB
    bool is_soft_tissue = false;              ///< scan / gingiva: pink, less glossy
};

struct LoadOutcome {
    std::vector<LoadedObject> objects;  ///< loose meshes (a case: its truth mesh, if any)
    /// A case: its document and its saved results.
    std::optional<app::Plan> plan;
    geo::Report report;
    std::string label;                ///< what was loaded, for the status bar
    bool replace_scene = true;        ///< a case replaces the scene; dropped meshes are added
    std::filesystem::path case_file;  ///< set when a case was opened
};

using LoadWork = std::function<geo::Result<LoadOutcome>(const geo::Progress&)>;

class LoadJob {
  public:
    LoadJob() = default;
    ~LoadJob() { cancel_and_join(); }
    LoadJob(const LoadJob&) = delete;
    LoadJob& operator=(const LoadJob&) = delete;

    /// Starts `work` on a new thread. Returns false (and does nothing) while a job is running.
    bool start(std::string title, LoadWork work);
    bool running() const { return running_.load(); }
    /// True when a finished job's result waits to be taken.
    bool has_result() const;
    std::optional<geo::Result<LoadOutcome>> take_result();

    void cancel() { cancel_.store(true); }
    void cancel_and_join();

    float progress() const { return progress_.load(); }
    std::string phase() const;
    const std::string& title() const { return title_; }

  private:
    std::jthread thread_;
    std::atomic<bool> running_{false};
    std::atomic<bool> cancel_{false};
    std::atomic<float> progress_{0.0f};
    mutable std::mutex mutex_;
    std::string phase_;
    std::string title_;
    std::optional<geo::Result<LoadOutcome>> result_;
};

/// Reads `paths` (one case.json, one CBCT, or mesh files of any supported format) and prepares
/// every mesh for display. A case: its plan with the saved results, and a tooth_truth.stl next to
/// the case file as a loose object (sample cases). A CBCT (is_cbct_path): a new unsaved case with
/// it as its CBCT, opened in the CBCT tool.
/// Errors: Io, InvalidInput, Unsupported (from the readers or the case), Cancelled.
[[nodiscard]] geo::Result<LoadOutcome> load_paths(const std::vector<std::filesystem::path>& paths,
                                                  const geo::Progress& progress = {});

/// Whether a path names a case file rather than a mesh (".json").
bool is_case_file(const std::filesystem::path& p);
/// Whether `p` is a CBCT by its content or name: a DICOM file under any name (or none), a folder
/// holding DICOM files, a NRRD or NIfTI volume.
bool is_cbct_path(const std::filesystem::path& p);

}  // namespace crownprep::gui
