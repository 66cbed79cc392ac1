#pragma once
// WorkflowController: the GUI-thread side of the planning tools. It starts the workflow's jobs,
// routes clicks in the 3-D view to the active tool, keeps the live margin and the ICP animation
// going frame by frame, keeps the CBCT slice textures and contours current, and adds the tools'
// markers, lines and planes to the frame's RenderScene.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/gui/app_state.h"
#include "geometry/volume/volume_slice.h"
#include "render/gl/texture.h"
#include "render/render_scene.h"

namespace crownprep::gui {

class WorkflowController {
  public:
    /// A case (or meshes) were opened: picks and seeds come from the case, slices centre.
    void on_loaded(AppState& state, const LoadOutcome& outcome);

    /// Runs a named step: "segment", "register", "fuse", "margin-tool", "cut", "propose-margin",
    /// "axis", "clear-registration", "clear-margin". Errors go to the log (and the return value,
    /// for scripts).
    geo::Result<void> run_action(AppState& state, const std::string& action);

    /// Per frame, GL thread: animation, margin re-trace, slice textures.
    void update(AppState& state);

    /// A click (not a drag) in the 3-D view hit `pick` (nullopt: missed). Returns true when the
    /// active tool used it (else it is an ordinary pick).
    bool on_click(AppState& state, const std::optional<Pick>& pick, int button);
    /// The cursor is over `pick` (nullopt: over nothing) at window pixel `cursor`; `screen_of`
    /// maps a scene point to window pixels. Returns true while the tool wants the mouse (a drag).
    bool on_hover(AppState& state, const std::optional<Pick>& pick, bool left_down,
                  bool left_pressed, const glm::dvec2& cursor,
                  const std::function<glm::dvec2(const glm::dvec3&)>& screen_of);
    bool dragging(const AppState& state) const { return state.flow.dragging.valid(); }

    /// The tools' markers, lines and slice planes for this frame.
    void add_to_scene(const AppState& state, render::RenderScene& scene, float marker_radius) const;

    /// Clicking at slice pixel (u, v) of pane `axis`: moves the other two slices there and sets the
    /// segmentation seed.
    void on_slice_click(AppState& state, geo::SliceAxis axis, double u, double v);

  private:
    void retrace_margin(AppState& state);
    void refresh_slices(AppState& state);
    void refresh_deviation(AppState& state);
    void update_preview(AppState& state, const Eigen::Vector3d& cursor_point);
    /// Where a new margin pick at `p` goes: between the two picks it lengthens the loop least.
    std::size_t margin_insert_index(const MarginState& margin, const Eigen::Vector3d& p) const;
    std::vector<Eigen::Vector3d>* handle_set(AppState& state, HandleRef::Set set) const;
    Eigen::Vector3d handle_world(const AppState& state, HandleRef::Set set,
                                 const Eigen::Vector3d& p) const;
    int preview_vertex_ = -1;

    std::array<render::gl::Texture2D, 3> textures_;
    render::gl::Texture3D volume_texture_;
    const geo::Volume* volume_uploaded_ = nullptr;
    glm::ivec3 volume_texture_dims_{0};
    int volume_stride_ = 1;
    void upload_volume(AppState& state);
    // Cached voxel-space vertices for the contours (recomputed when the transform changes).
    struct VoxelMesh {
        const geo::TriMesh* mesh = nullptr;
        Eigen::Matrix4d transform = Eigen::Matrix4d::Zero();
        std::vector<Eigen::Vector3f> voxels;
        std::vector<std::array<std::uint32_t, 3>> triangles;
    };
    VoxelMesh scan_voxels_, tooth_voxels_;
    const geo::TriMesh* deviation_target_ = nullptr;
};

}  // namespace crownprep::gui
