#pragma once
// A planning tool of the window: one file per tool behind this small interface, all listed in one
// table (tool_table) that the PLAN panel, the script verbs and `crownprep gui --help` read.
// Adding a stage means adding its stage file (app/case/stages/), its tool file here and tests.
//
// A tool's logic (clicks, hover, drags, actions, what it adds to the scene) runs without a window:
// it edits the plan through ToolContext and never touches GL; images it wants drawn go through
// GpuImages, which the window implements with textures and tests with nothing.

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "app/gui/app_state.h"
#include "render/render_scene.h"

namespace crownprep::gui {

/// RGBA8 pixels for a texture (row 0 first).
struct ImageRgba {
    std::vector<std::uint8_t> pixels;
    int width = 0, height = 0;
};

/// Textures for the images tools draw (slices). The window uploads them; tests return 0.
class GpuImages {
  public:
    virtual ~GpuImages() = default;
    /// The GL texture showing `image` under `key`, uploaded when `revision` changed.
    virtual unsigned texture(const std::string& key, const ImageRgba& image, std::uint64_t revision) = 0;
    /// A 3-D texture of `volume` (R16, HU + 32768), at most 256 samples per axis; returns the
    /// texture and its dims (0 when it cannot be made).
    virtual unsigned volume_texture(const geo::Volume& volume, glm::ivec3& dims, int& stride) = 0;
};

/// What a tool sees of the window: the state, the plan's verbs, and the screen mapping.
class ToolContext {
  public:
    ToolContext(AppState& state, GpuImages& images) : state_(state), images_(images) {}
    AppState& state() { return state_; }
    const AppState& state() const { return state_; }
    const app::Plan& plan() const { return state_.plan; }
    GpuImages& images() { return images_; }
    Log& log() { return state_.log; }

    /// An undoable edit of the case document: one step labelled `label`.
    void edit(const std::string& label, const std::function<void(app::Case&)>& change);
    /// A change that continues the open multi-change edit (begin_edit ... end_edit), e.g. a drag.
    void change(const std::function<void(app::Case&)>& change);
    void begin_edit(const std::string& label);
    void end_edit();
    /// Runs a stage because the user asked (a button, a script action): its result is one
    /// undoable step. Errors: the stage's prepare error (what to do first).
    geo::Result<void> run_stage(app::StageId stage, const std::string& label);
    bool stage_running(app::StageId stage) const { return state_.jobs.running(stage); }

    /// Window position (pixels, top-left origin) of a scene point; set by the window each frame.
    std::function<glm::dvec2(const Eigen::Vector3d&)> screen_of;
    /// The surface point under a window position (nullopt: nothing); set by the window.
    std::function<std::optional<Pick>(const glm::dvec2&)> pick_at;

  private:
    AppState& state_;
    GpuImages& images_;
};

/// The cursor over the 3-D view.
struct HoverEvent {
    std::optional<Pick> pick;  ///< the surface under the cursor
    glm::dvec2 cursor{0.0};    ///< window pixels
    bool left_down = false;
    bool left_pressed = false;  ///< pressed this frame
};

/// A verb a tool offers to scripts (`action NAME ARGS...` or `NAME ARGS...`) and to --help.
struct ToolAction {
    const char* name;  ///< "cut", "slice"
    int min_args = 0, max_args = 0;
    const char* args;  ///< "AXIS INDEX" for the help text ("" for none)
    const char* help;
};

class Tool {
  public:
    virtual ~Tool() = default;
    virtual const char* key() const = 0;    ///< "margin": `tool margin`, case view.tool
    virtual const char* label() const = 0;  ///< "Margin": the PLAN panel's button
    virtual const char* help() const = 0;   ///< one line: what a click does here
    virtual std::vector<ToolAction> actions() const { return {}; }
    /// Runs one of actions(); `args` already counted. Errors: InvalidInput (bad arguments),
    /// NotFound (not possible yet: the message says what to do first), the stage's errors.
    virtual geo::Result<void> run_action(ToolContext& ctx, const std::string& name,
                                         const std::vector<std::string>& args);
    /// The tool became active (set up views, start preparing what it needs).
    virtual void activate(ToolContext&) {}
    /// The PLAN panel's body for this tool (ImGui, inside the panel window).
    virtual void panel(ToolContext&) {}
    /// Drawn over the 3-D view each frame (ImGui draw lists): labels, legends, slice panes.
    virtual void overlay(ToolContext&) {}
    /// A click (not a drag) in the 3-D view at `pick` (nullopt: missed); button 0 left, 1 right.
    /// Returns true when the tool used it (otherwise it is an ordinary pick).
    virtual bool click(ToolContext&, const std::optional<Pick>&, int /*button*/) { return false; }
    /// The cursor moved or a button changed over the view. Returns true while the tool holds the
    /// mouse (a drag), so the camera does not move.
    virtual bool hover(ToolContext&, const HoverEvent&) { return false; }
    /// Per frame (UI thread): follow new outputs, keep colour fields current.
    virtual void update(ToolContext&) {}
    /// The tool's markers, lines and planes for this frame.
    virtual void add_to_scene(const ToolContext&, render::RenderScene&, float /*marker_radius_mm*/) const {}
    /// Scripts wait while this is true (an animation the tool plays).
    virtual bool busy(const ToolContext&) const { return false; }
    /// Its state for `state PATH` (tests).
    virtual nlohmann::json state_json(const ToolContext&) const { return nullptr; }
    /// Called when a stage output was stored (the tool may start an animation, recolour).
    virtual void on_stored(ToolContext&, app::StageId) {}
};

/// Every tool, in the PLAN panel's order (one instance each, owned by the set).
class ToolSet {
  public:
    ToolSet();
    ~ToolSet();
    std::span<const std::unique_ptr<Tool>> tools() const { return tools_; }
    Tool* find(std::string_view key) const;
    /// The tool that offers action `name`, or null.
    Tool* owner_of_action(std::string_view name) const;
    Tool& active(const AppState& state) const;

  private:
    std::vector<std::unique_ptr<Tool>> tools_;
};

// The tools (one file each under app/gui/tools/).
std::unique_ptr<Tool> make_view_tool();
std::unique_ptr<Tool> make_cbct_tool();
std::unique_ptr<Tool> make_margin_tool();
std::unique_ptr<Tool> make_register_tool();
std::unique_ptr<Tool> make_axis_tool();
std::unique_ptr<Tool> make_design_tool();
std::unique_ptr<Tool> make_evaluation_tool();
std::unique_ptr<Tool> make_laser_tool();

}  // namespace crownprep::gui
