#pragma once
// AppState: what the window shows and edits. The plan (the case document and its stage outputs)
// is the model; the scene objects are a view of its outputs, rebuilt when an output's revision
// changes (plan_view.h); the rest is view state (camera, section, log, picks).

#include <glm/glm.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/case/history.h"
#include "app/case/plan.h"
#include "app/gui/display_mesh.h"
#include "app/gui/load_job.h"
#include "app/gui/playback.h"
#include "app/gui/stage_runner.h"
#include "geometry/core/mesh.h"
#include "geometry/spatial/bvh.h"
#include "render/mesh_renderable.h"
#include "render/render_scene.h"
#include "render/view/camera.h"

namespace crownprep::gui {

enum class LogLevel { Info, Warning, Error };

struct LogEntry {
    LogLevel level = LogLevel::Info;
    std::string text;
    double time_s = 0.0;  ///< seconds since the app started
};

/// Messages for the Log panel and the status bar (GUI thread only). Never a blocking modal.
class Log {
  public:
    void info(std::string text) { add(LogLevel::Info, std::move(text)); }
    void warn(std::string text) { add(LogLevel::Warning, std::move(text)); }
    void error(std::string text) { add(LogLevel::Error, std::move(text)); }
    void add(LogLevel level, std::string text);
    const std::vector<LogEntry>& entries() const { return entries_; }
    void clear() { entries_.clear(); }
    /// The latest warning or error not yet dismissed (for the status bar).
    const LogEntry* latest_problem() const;
    void dismiss_problems() { dismissed_ = entries_.size(); }

  private:
    std::vector<LogEntry> entries_;
    std::size_t dismissed_ = 0;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Names of the scene objects that show plan outputs.
inline constexpr const char* kScanObject = "scan";
inline constexpr const char* kCtToothObject = "CT tooth";
inline constexpr const char* kCtPulpObject = "CT pulp";
inline constexpr const char* kScanCrownObject = "scan crown";
inline constexpr const char* kGingivaObject = "gingiva";
inline constexpr const char* kFusedObject = "fused tooth";
inline constexpr const char* kPulpObject = "pulp";
inline constexpr const char* kClinicalCrownObject = "clinical crown";
inline constexpr const char* kRootObject = "root";
inline constexpr const char* kPreparationObject = "preparation";
inline constexpr const char* kAblationObject = "ablation result";
inline constexpr const char* kTruthObject = "tooth (truth)";

/// One mesh in the scene: a view of a plan output, or a mesh file opened on its own.
struct ViewObject {
    std::string name;
    std::filesystem::path source;
    std::shared_ptr<const geo::TriMesh> mesh;
    std::shared_ptr<const DisplayMesh> display;  ///< BVH + GPU arrays
    std::unique_ptr<render::MeshRenderable> gpu;
    render::Material material;
    bool visible = true;
    bool soft_tissue = false;
    /// Object frame -> scene (scan) frame: the registration for CT-frame objects, else identity.
    Eigen::Isometry3d to_world = Eigen::Isometry3d::Identity();
    render::FieldColoring field;
    std::size_t num_vertices = 0, num_triangles = 0;
    geo::BoundingBox bounds;  ///< object frame
    /// The plan output it shows (nullopt: a loose mesh file) and that output's revision.
    std::optional<app::StageId> stage;
    std::uint64_t revision = 0;
    /// Which per-vertex field the GPU holds (so a field is uploaded once, not every frame).
    std::uint64_t field_key = 0;
    geo::BoundingBox world_bounds() const;
    const geo::TriangleBvh* bvh() const { return display ? display->bvh.get() : nullptr; }
};

/// The last picked surface point.
struct Pick {
    glm::dvec3 point{0.0};     ///< mm, exact (BVH ray cast in double), scene (scan) frame
    glm::dvec3 local{0.0};     ///< the same point in the hit object's own frame
    std::string object;        ///< name of the hit object
    std::uint32_t triangle = 0;
    glm::dvec2 pixel{0.0};     ///< window position that was clicked
    double distance_mm = 0.0;  ///< from the eye
    Eigen::Vector3d scan() const { return {point.x, point.y, point.z}; }
    Eigen::Vector3d object_frame() const { return {local.x, local.y, local.z}; }
};

struct ClipSettings {
    bool enabled = false;
    int axis = 1;           ///< 0 = x (mesiodistal), 1 = y (buccolingual), 2 = z (occlusal)
    bool flip = false;      ///< false: the half facing the camera is cut away
    float position = 0.5f;  ///< 0..1 across the scene bounds along the axis
};

/// Work the panels ask for; the viewer runs it after ImGui::Render() (errors go to the log).
enum class CommandKind {
    Open,
    OpenSample,
    Save,
    SaveAs,
    Undo,
    Redo,
    Screenshot,
    ScreenshotWindow,
    Fit,
    SetView,
    ClearPicks,
    Action,        ///< a tool action: arg = "name [args]"
    RunWholePlan,  ///< bring every stale stage up to date
    Tool,          ///< switch tool: arg = key
};

struct UiCommand {
    CommandKind kind;
    std::string arg;
};

struct AppState {
    // [SECTION] the document
    app::Plan plan;
    app::EditHistory history;
    std::filesystem::path case_file;  ///< empty: nothing saved yet (meshes only)
    bool has_case = false;
    /// The document and, per stage, the inputs id of its output as last saved / opened
    /// ("modified" compares with them).
    app::Case saved_doc;
    std::array<std::uint64_t, app::kStageCount> saved_revisions{};
    /// Downstream stages that were computed before follow changes of their inputs by themselves.
    bool auto_follow = true;
    /// "Bring the plan up to date" is under way: every stale stage runs once what it reads is
    /// current (drive_plan), until none is stale or one fails or lacks an input.
    bool run_whole_plan = false;
    /// Per stage: the inputs whose run failed (not retried by itself) and why.
    std::array<app::ContentId, app::kStageCount> failed_input{};
    std::array<std::string, app::kStageCount> stage_error;

    // [SECTION] jobs and animation
    StageRunner jobs;
    LoadJob load;  ///< opening a case or mesh files, the sample
    Playback playback;
    DisplayCache display_cache;

    // [SECTION] the scene
    std::vector<ViewObject> objects;
    std::map<std::string, bool> visibility;  ///< the user's show/hide per object name
    std::optional<Pick> last_pick;
    std::vector<Pick> picks;  ///< plain picks this session (markers)
    render::Camera camera;
    ClipSettings clip;
    render::Background background;
    Log log;
    std::string loaded_label;
    std::string active_tool = "view";
    /// While an animation shows an intermediate registration: where the CT-frame objects are.
    std::optional<Eigen::Isometry3d> ct_placement_override;

    // [SECTION] UI fields (edited by panels)
    std::string open_path;
    std::string save_path;
    std::string screenshot_path = "crownprep-view.png";
    bool show_log = true;
    float fps = 0.0f;
    float frame_ms = 0.0f;

    std::vector<UiCommand> pending;
    void queue(CommandKind kind, std::string arg = {}) { pending.push_back({kind, std::move(arg)}); }

    /// The document or an output differs from what was last saved.
    bool modified() const;
    /// Union of the visible objects' bounds (all objects when none is visible).
    geo::BoundingBox scene_bounds() const;
    /// The clip plane for the renderer from `clip` and the scene bounds.
    render::ClipPlane clip_plane() const;
    std::size_t total_triangles() const;
    ViewObject* find(const std::string& name);
    const ViewObject* find(const std::string& name) const;
};

}  // namespace crownprep::gui
