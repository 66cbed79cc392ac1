#pragma once
// AppState: everything the window shows and edits, as plain data. Panels read and edit it; the
// viewer loop runs the work (loads, picks, screenshots) and owns the GL objects inside it.

#include <glm/glm.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/case/case_file.h"
#include "app/gui/load_job.h"
#include "app/gui/workflow.h"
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

/// One mesh in the scene.
struct ViewObject {
    std::string name;
    std::filesystem::path source;
    std::shared_ptr<const geo::TriMesh> mesh;
    std::shared_ptr<const geo::TriangleBvh> bvh;
    std::unique_ptr<render::MeshRenderable> gpu;
    render::Material material;
    bool visible = true;
    /// Object frame → scene (scan) frame: the registration for the CT tooth, identity otherwise.
    Eigen::Isometry3d to_world = Eigen::Isometry3d::Identity();
    render::FieldColoring field;  ///< how the GPU field (if any) colours it
    std::size_t num_vertices = 0, num_triangles = 0;
    geo::BoundingBox bounds;  ///< object frame
    geo::BoundingBox world_bounds() const;
};

/// The last picked surface point.
struct Pick {
    glm::dvec3 point{0.0};   ///< mm, exact (BVH ray cast in double), scene frame
    glm::dvec3 local{0.0};   ///< the same point in the hit object's own frame
    std::string object;      ///< name of the hit object
    std::uint32_t triangle = 0;
    glm::dvec2 pixel{0.0};   ///< window position that was clicked
    double distance_mm = 0.0;  ///< from the eye
};

struct ClipSettings {
    bool enabled = false;
    int axis = 1;          ///< 0 = x (mesiodistal), 1 = y (buccolingual), 2 = z (occlusal)
    bool flip = false;     ///< false: the half facing the camera is cut away
    float position = 0.5f; ///< 0..1 across the scene bounds along the axis
};

/// Work the panels ask for; the viewer runs it after ImGui::Render() (errors go to the log).
/// Action: a workflow step named by `arg` (see run_workflow_action).
enum class CommandKind { Open, OpenSample, Screenshot, ScreenshotWindow, Fit, SetView, ClearPicks, Action };

struct UiCommand {
    CommandKind kind;
    std::string arg;  ///< path or view name
};

struct AppState {
    std::vector<ViewObject> objects;
    std::optional<Pick> last_pick;
    std::vector<Pick> picks;  ///< all picks this session, newest last (markers)
    render::Camera camera;
    ClipSettings clip;
    render::Background background;
    Log log;
    LoadJob job;
    std::string loaded_label;  ///< "case 'sample' (3 meshes)", for the status bar
    std::filesystem::path case_file;
    std::optional<app::Case> case_data;  ///< the open case (picks, parameters), when one is open
    Workflow flow;

    // UI fields (edited by panels).
    std::string open_path;
    std::string screenshot_path = "crownprep-view.png";
    bool show_log = true;
    bool show_demo_lights = false;
    float fps = 0.0f;
    float frame_ms = 0.0f;

    std::vector<UiCommand> pending;
    void queue(CommandKind kind, std::string arg = {}) { pending.push_back({kind, std::move(arg)}); }

    /// Union of the visible objects' bounds (all objects when none is visible).
    geo::BoundingBox scene_bounds() const;
    /// The clip plane for the renderer from `clip` and the scene bounds.
    render::ClipPlane clip_plane() const;
    std::size_t total_triangles() const;
    ViewObject* find(const std::string& name);
    const ViewObject* find(const std::string& name) const;
};

}  // namespace crownprep::gui
