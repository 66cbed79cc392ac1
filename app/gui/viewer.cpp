// The interactive window: the shell around the plan and its tools.
//
// [SECTION] Textures for the tools
// [SECTION] Scene snapshot and screenshots
// [SECTION] Opening, saving, recovery
// [SECTION] Commands (from panels, keys, drops and scripts)
// [SECTION] Mouse and keyboard
// [SECTION] The frame loop

#include "app/gui/viewer.h"

#include <epoxy/gl.h>
#include <glm/gtc/type_ptr.hpp>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "app/case/stages.h"
#include "app/cli/commands.h"
#include "app/gui/app_state.h"
#include "app/gui/image_file.h"
#include "app/gui/panels/panels.h"
#include "app/gui/picking.h"
#include "app/gui/plan_view.h"
#include "app/gui/state_json.h"
#include "app/gui/tools/tool.h"
#include "geometry/io/atomic_file.h"
#include "render/gl/framebuffer.h"
#include "render/gl/gl_check.h"
#include "render/gl/texture.h"
#include "render/renderer.h"

namespace crownprep::gui {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFontPaths[] = {
    CROWNPREP_ASSET_DIR "/fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
};
constexpr const char* kFitCbct = "@cbct";
constexpr double kAutosaveSeconds = 30.0;

std::string g_glfw_error;
void on_glfw_error(int code, const char* text) {
    g_glfw_error = "GLFW error " + std::to_string(code) + ": " + (text ? text : "");
}

std::vector<fs::path> split_paths(const std::string& joined) {
    std::vector<fs::path> out;
    std::istringstream in(joined);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) out.emplace_back(line);
    return out;
}

std::string format_mm(const glm::dvec3& p) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.4f, %.4f, %.4f) mm", p.x, p.y, p.z);
    return buf;
}

std::vector<std::string> split_words(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

// [SECTION] Textures for the tools

class GlImages final : public GpuImages {
  public:
    unsigned texture(const std::string& key, const ImageRgba& image, std::uint64_t revision) override {
        Slot& s = slots_[key];
        if (s.revision != revision && image.width > 0) {
            s.texture.upload(image.pixels, image.width, image.height);
            s.revision = revision;
        }
        return s.texture.id();
    }
    unsigned volume_texture(const geo::Volume& v, glm::ivec3& dims, int& stride) override {
        if (&v != volume_) {
            // At most 256 samples along any axis: a chairside GPU (or llvmpipe) keeps its frame
            // rate and the 3-D overview needs no more; the slices keep full resolution.
            const int longest = std::max({v.dims[0], v.dims[1], v.dims[2]});
            stride_ = std::max(1, (longest + 255) / 256);
            const int s = stride_;
            dims_ = glm::ivec3((v.dims[0] + s - 1) / s, (v.dims[1] + s - 1) / s, (v.dims[2] + s - 1) / s);
            std::vector<std::uint16_t> samples(static_cast<std::size_t>(dims_.x) * dims_.y * dims_.z);
            std::size_t at = 0;
            for (int k = 0; k < dims_.z; ++k)
                for (int j = 0; j < dims_.y; ++j)
                    for (int i = 0; i < dims_.x; ++i)
                        samples[at++] = static_cast<std::uint16_t>(static_cast<int>(v.at(i * s, j * s, k * s)) + 32768);
            volume_texture_.upload(samples, dims_.x, dims_.y, dims_.z);
            volume_ = &v;
        }
        dims = dims_;
        stride = stride_;
        return volume_texture_.id();
    }

  private:
    struct Slot {
        render::gl::Texture2D texture;
        std::uint64_t revision = 0;
    };
    std::map<std::string, Slot> slots_;
    render::gl::Texture3D volume_texture_;
    const geo::Volume* volume_ = nullptr;
    glm::ivec3 dims_{0};
    int stride_ = 1;
};

class Viewer {
  public:
    explicit Viewer(const ViewerOptions& options) : options_(options), script_(options.script) {}
    ~Viewer();
    int run();

    void on_drop(int count, const char** paths) {
        std::string joined;
        for (int i = 0; i < count; ++i) joined += std::string(paths[i]) + "\n";
        state_.queue(CommandKind::Open, joined);
    }
    void on_close_request() {
        if (state_.modified() && !discard_confirmed_) {
            glfwSetWindowShouldClose(window_, GLFW_FALSE);
            ask_close_ = true;
        }
    }

  private:
    bool init_window();
    void init_imgui();
    void frame();

    render::RenderScene snapshot() const;
    geo::Result<void> screenshot_view(const fs::path& path);
    geo::Result<void> screenshot_window(const fs::path& path);

    void start_load(const std::vector<fs::path>& paths);
    void start_sample();
    void adopt_load_result();
    void fit(const std::string& object_name = {});
    void check_recovery();
    void autosave();

    void run_commands();
    bool run_script_step();
    geo::Result<void> execute(const ScriptCommand& cmd);
    geo::Result<void> run_tool_action(const std::string& name, const std::vector<std::string>& args);
    void set_tool(const std::string& key);
    geo::Result<void> save(const fs::path& path);
    void record_pick(const glm::dvec2& window_px, bool focus);
    std::optional<Pick> pick_at(const glm::dvec2& window_px) const;
    glm::dvec2 window_of(const Eigen::Vector3d& scene_point) const;
    void click_in_view(const glm::dvec2& window_px, int button);
    bool busy_for_script() const;

    void handle_input();
    glm::ivec2 framebuffer_size() const;
    glm::ivec2 window_size() const;
    glm::dvec2 window_to_framebuffer(const glm::dvec2& p) const;

    ViewerOptions options_;
    std::vector<ScriptCommand> script_;
    std::size_t script_pos_ = 0;
    int wait_frames_ = 0;
    bool script_failed_ = false;
    bool quit_ = false;

    GLFWwindow* window_ = nullptr;
    bool imgui_ready_ = false;
    AppState state_;
    ToolSet tools_;
    std::unique_ptr<GlImages> images_ = std::make_unique<GlImages>();
    std::unique_ptr<ToolContext> ctx_;
    std::string activated_tool_;
    PanelLayout layout_;
    std::unique_ptr<render::Renderer> renderer_;
    std::optional<render::gl::Framebuffer> view_fb_;
    bool drag_in_view_ = false;
    int drag_button_ = -1;
    bool tool_holds_mouse_ = false;
    bool ask_close_ = false, discard_confirmed_ = false;
    bool fit_pending_ = false;
    std::optional<app::Case> recovered_;
    std::string recovered_label_;
    Eigen::Vector3d camera_frame_up_ = Eigen::Vector3d::Zero();
    std::string title_;
    std::chrono::steady_clock::time_point last_frame_ = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point last_autosave_ = std::chrono::steady_clock::now();
};

Viewer::~Viewer() {
    state_.load.cancel_and_join();
    state_.jobs.cancel_all();
    state_.jobs.join_all();
    // GL objects die while the context is still current.
    state_.objects.clear();
    images_.reset();
    view_fb_.reset();
    renderer_.reset();
    if (imgui_ready_) {
        ImGui_ImplOpenGL3_Shutdown();
        ImGui_ImplGlfw_Shutdown();
        ImGui::DestroyContext();
    }
    if (window_) glfwDestroyWindow(window_);
    glfwTerminate();
}

bool Viewer::init_window() {
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) {
        std::fprintf(stderr, "crownprep gui: cannot open a window (%s). Is there a display? Try xvfb-run, "
                             "or 'crownprep render' for offscreen images.\n", g_glfw_error.c_str());
        return false;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_SAMPLES, 0);  // the 3D view has its own MSAA target
    window_ = glfwCreateWindow(options_.width, options_.height, "crownprep", nullptr, nullptr);
    if (!window_) {
        std::fprintf(stderr, "crownprep gui: no OpenGL 3.3 core window (%s)\n", g_glfw_error.c_str());
        return false;
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(script_.empty() ? 1 : 0);
    glfwSetWindowUserPointer(window_, this);
    glfwSetDropCallback(window_, [](GLFWwindow* w, int count, const char** paths) {
        static_cast<Viewer*>(glfwGetWindowUserPointer(w))->on_drop(count, paths);
    });
    glfwSetWindowCloseCallback(window_, [](GLFWwindow* w) {
        static_cast<Viewer*>(glfwGetWindowUserPointer(w))->on_close_request();
    });
    return true;
}

void Viewer::init_imgui() {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini in the user's folder
    float xscale = 1.0f, yscale = 1.0f;
    glfwGetWindowContentScale(window_, &xscale, &yscale);
    layout_.scale = std::max(1.0f, xscale);
    layout_.sidebar_width = 372.0f * layout_.scale;
    layout_.status_height = 34.0f * layout_.scale;
    bool font = false;
    for (const char* path : kFontPaths) {
        std::error_code ec;
        if (!fs::exists(path, ec)) continue;
        ImFontConfig cfg;
        cfg.OversampleH = 3;
        cfg.OversampleV = 2;
        if (io.Fonts->AddFontFromFileTTF(path, 17.0f * layout_.scale, &cfg)) {
            font = true;
            state_.log.info(std::string("font: ") + path);
            break;
        }
    }
    if (!font) {
        ImFontConfig cfg;
        cfg.SizePixels = 13.0f * layout_.scale;
        io.Fonts->AddFontDefault(&cfg);
        state_.log.info("font: ImGui default (install fonts-dejavu-core for a nicer one)");
    }
    apply_theme(layout_.scale);
    ImGui_ImplGlfw_InitForOpenGL(window_, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    imgui_ready_ = true;
}

// [SECTION] Scene snapshot and screenshots

render::RenderScene Viewer::snapshot() const {
    render::RenderScene scene;
    scene.camera = state_.camera;
    scene.background = state_.background;
    scene.clip = state_.clip_plane();
    for (const auto& o : state_.objects) {
        render::DrawObject d;
        d.mesh = o.gpu.get();
        d.material = o.material;
        d.visible = o.visible;
        d.model = glm::mat4(glm::dmat4(glm::make_mat4(o.to_world.matrix().data())));
        d.field = o.field;
        scene.objects.push_back(d);
    }
    const float r = std::max(0.012f * state_.camera.scene_radius(), 0.03f);
    for (const auto& t : tools_.tools()) t->add_to_scene(*ctx_, scene, r);
    for (std::size_t i = 0; i < state_.picks.size(); ++i) {
        const bool last = i + 1 == state_.picks.size();
        render::Marker m;
        m.position = glm::vec3(state_.picks[i].point);
        m.radius = last ? r : 0.75f * r;
        m.color = last ? render::kMarkerBlue : glm::vec3(0.45f, 0.62f, 0.80f);
        scene.markers.push_back(m);
    }
    return scene;
}

geo::Result<void> Viewer::screenshot_view(const fs::path& path) {
    const glm::ivec2 size = framebuffer_size();
    auto pixels = renderer_->render_rgba(snapshot(), size, 8);
    if (!pixels) return pixels.error();
    return write_png(path, *pixels, size.x, size.y);
}

geo::Result<void> Viewer::screenshot_window(const fs::path& path) {
    // Called after the UI is drawn and before the swap: the back buffer holds the whole window.
    const glm::ivec2 size = framebuffer_size();
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(size.x) * size.y * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, size.x, size.y, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    const std::size_t row = static_cast<std::size_t>(size.x) * 4;
    std::vector<std::uint8_t> flipped(pixels.size());
    for (int y = 0; y < size.y; ++y)
        std::memcpy(flipped.data() + static_cast<std::size_t>(y) * row,
                    pixels.data() + static_cast<std::size_t>(size.y - 1 - y) * row, row);
    for (std::size_t i = 3; i < flipped.size(); i += 4) flipped[i] = 255;
    return write_png(path, flipped, size.x, size.y);
}

// [SECTION] Opening, saving, recovery

void Viewer::start_load(const std::vector<fs::path>& paths) {
    if (paths.empty()) return;
    if (state_.load.running()) {
        state_.log.warn("still loading: wait for it or cancel it, then open again");
        return;
    }
    std::string title = "Opening " + (paths.size() == 1 ? paths[0].filename().string()
                                                         : std::to_string(paths.size()) + " files");
    state_.log.info(title);
    state_.load.start(title, [paths](const geo::Progress& p) { return load_paths(paths, p); });
}

void Viewer::start_sample() {
    if (state_.load.running()) {
        state_.log.warn("still loading: wait for it or cancel it, then open again");
        return;
    }
    state_.log.info("Opening the built-in sample case");
    state_.load.start("Preparing the sample case", [](const geo::Progress& p) -> geo::Result<LoadOutcome> {
        p.report(0.02, "generating the sample (first run only)");
        std::string file = cli::ensure_default_sample();
        if (file.empty())
            return geo::make_error(geo::ErrorCode::NotFound,
                                   "the built-in sample case could not be prepared (see the terminal); "
                                   "open a case or mesh instead");
        if (p.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
        return load_paths({fs::path(file)}, p);
    });
}

void Viewer::adopt_load_result() {
    if (state_.load.running() || !state_.load.has_result()) return;
    auto result = state_.load.take_result();
    if (!result) return;
    if (!*result) {
        const auto& e = result->error();
        if (e.code == geo::ErrorCode::Cancelled) state_.log.info("loading cancelled; the scene is unchanged");
        else state_.log.error(e.message);
        if (e.code != geo::ErrorCode::Cancelled && script_pos_ > 0) script_failed_ = true;
        return;
    }
    LoadOutcome& out = **result;
    for (const auto& w : out.report.warnings) state_.log.warn(w);
    if (out.replace_scene) {
        state_.objects.clear();
        state_.picks.clear();
        state_.last_pick.reset();
        state_.loaded_label = out.label;
    } else {
        state_.loaded_label = state_.objects.empty() ? out.label : state_.loaded_label + " + " + out.label;
    }
    if (out.plan) {
        adopt_plan(state_, std::move(*out.plan),
                   out.case_file.empty() ? fs::path() : fs::absolute(out.case_file));
        activated_tool_.clear();
        check_recovery();
    }
    for (auto& lo : out.objects) {
        ViewObject o;
        o.name = lo.name;
        o.source = lo.source;
        o.mesh = lo.mesh;
        o.display = lo.display;
        o.gpu = std::make_unique<render::MeshRenderable>(*lo.display->gpu);
        o.num_vertices = o.display->gpu->num_vertices();
        o.num_triangles = o.display->gpu->num_triangles();
        o.bounds = o.display->bounds;
        o.soft_tissue = lo.is_soft_tissue;
        o.material.color = lo.color;
        o.material.gloss = lo.is_soft_tissue ? 0.35f : 0.62f;
        o.material.specular = lo.is_soft_tissue ? 0.22f : 0.50f;
        // A case's ground truth is listed, one click away; dropped meshes show.
        o.visible = !out.plan;
        state_.log.info("loaded " + o.name + ": " + std::to_string(o.num_triangles) + " triangles");
        state_.objects.push_back(std::move(o));
    }
    fit_pending_ = true;
}

void Viewer::check_recovery() {
    recovered_.reset();
    if (state_.case_file.empty()) return;
    const fs::path rec = recovery_file(state_.case_file);
    std::error_code ec;
    if (!fs::exists(rec, ec)) return;
    if (fs::last_write_time(rec, ec) < fs::last_write_time(state_.case_file, ec)) {
        remove_recovery(state_.case_file);
        return;
    }
    std::ifstream in(rec);
    std::stringstream text;
    text << in.rdbuf();
    auto c = app::parse_case(text.str(), state_.case_file.parent_path());
    if (!c || c->same_document(state_.plan.doc())) {
        remove_recovery(state_.case_file);
        return;
    }
    recovered_ = *c;
    recovered_label_ = "Unsaved changes to " + state_.case_file.filename().string() +
                       " were kept when crownprep last stopped.";
    state_.log.warn(recovered_label_ + " Restore them with the banner at the top.");
}

void Viewer::autosave() {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_autosave_).count() < kAutosaveSeconds) return;
    last_autosave_ = now;
    if (!state_.modified() || state_.case_file.empty()) return;
    if (auto r = write_recovery(state_); !r) state_.log.warn("autosave: " + r.error().message);
}

geo::Result<void> Viewer::save(const fs::path& path) {
    auto r = save_case_file(state_, path);
    if (!r) state_.log.error("save failed: " + r.error().message);
    return r;
}

void Viewer::fit(const std::string& object_name) {
    geo::BoundingBox b;
    if (object_name == kFitCbct) {
        // The CBCT's box as placed in the scene (in its own frame until registered).
        auto v = state_.plan.output<app::VolumeOutput>();
        if (!v) return;
        const geo::BoundingBox grid = v->volume->grid().bounds();
        const Eigen::Isometry3d T = state_.plan.frames().ct_to_scan;
        for (int c = 0; c < 8; ++c)
            b.extend(T * Eigen::Vector3d((c & 1) ? grid.max.x() : grid.min.x(), (c & 2) ? grid.max.y() : grid.min.y(),
                                         (c & 4) ? grid.max.z() : grid.min.z()));
    } else if (!object_name.empty()) {
        for (const auto& o : state_.objects)
            if (o.name == object_name) b.extend(o.world_bounds());
    } else {
        b = state_.scene_bounds();
    }
    if (b.empty()) return;
    const Eigen::Vector3d c = b.center();
    state_.camera.fit(glm::vec3(c.x(), c.y(), c.z()), static_cast<float>(0.5 * b.size().norm()));
    geo::BoundingBox all = state_.scene_bounds();
    state_.camera.set_scene_radius(std::max(state_.camera.scene_radius(), static_cast<float>(0.5 * all.size().norm())));
}

// [SECTION] Commands (from panels, keys, drops and scripts)

void Viewer::set_tool(const std::string& key) {
    if (!tools_.find(key)) return;
    state_.active_tool = key;
}

geo::Result<void> Viewer::run_tool_action(const std::string& name, const std::vector<std::string>& args) {
    Tool* t = tools_.owner_of_action(name);
    if (!t) return geo::make_error(geo::ErrorCode::InvalidInput, "no tool has the action '" + name + "'");
    auto r = t->run_action(*ctx_, name, args);
    if (!r) state_.log.warn(r.error().message);
    return r;
}

void Viewer::run_commands() {
    auto pending = std::move(state_.pending);
    state_.pending.clear();
    for (const auto& cmd : pending) {
        try {
            switch (cmd.kind) {
                case CommandKind::Open: start_load(split_paths(cmd.arg)); break;
                case CommandKind::OpenSample: start_sample(); break;
                case CommandKind::Save:
                    if (!state_.case_file.empty()) (void)save(state_.case_file);
                    else state_.log.warn("this scene has no case file yet: use Save As");
                    break;
                case CommandKind::SaveAs: (void)save(cmd.arg); break;
                case CommandKind::Undo: undo(state_); break;
                case CommandKind::Redo: redo(state_); break;
                case CommandKind::RunWholePlan:
                    run_whole_plan(state_);
                    break;
                case CommandKind::Fit: fit(cmd.arg); break;
                case CommandKind::SetView:
                    if (auto v = render::parse_named_view(cmd.arg)) state_.camera.set_view(*v);
                    break;
                case CommandKind::Tool: set_tool(cmd.arg); break;
                case CommandKind::Action: {
                    auto words = split_words(cmd.arg);
                    if (!words.empty()) (void)run_tool_action(words[0], {words.begin() + 1, words.end()});
                    break;
                }
                case CommandKind::ClearPicks:
                    state_.picks.clear();
                    state_.last_pick.reset();
                    break;
                case CommandKind::Screenshot:
                case CommandKind::ScreenshotWindow: {
                    auto r = cmd.kind == CommandKind::Screenshot ? screenshot_view(cmd.arg) : screenshot_window(cmd.arg);
                    if (r) state_.log.info("screenshot saved: " + cmd.arg);
                    else state_.log.error(r.error().message);
                    break;
                }
            }
        } catch (const std::exception& e) {  // one command fails, the app keeps running
            state_.log.error(std::string("command failed: ") + e.what());
        }
    }
}

std::optional<Pick> Viewer::pick_at(const glm::dvec2& window_px) const {
    auto pick = pick_surface(state_, window_to_framebuffer(window_px), framebuffer_size());
    if (pick) pick->pixel = window_px;
    return pick;
}

glm::dvec2 Viewer::window_of(const Eigen::Vector3d& p) const {
    const glm::ivec2 win = window_size();
    const float aspect = static_cast<float>(framebuffer_size().x) / static_cast<float>(framebuffer_size().y);
    const glm::vec4 clip = state_.camera.projection_matrix(aspect) * state_.camera.view_matrix() *
                           glm::vec4(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), 1.0f);
    if (clip.w <= 0.0f) return {-1e9, -1e9};
    const glm::vec2 ndc = glm::vec2(clip) / clip.w;
    return {(0.5 * ndc.x + 0.5) * win.x, (0.5 - 0.5 * ndc.y) * win.y};
}

void Viewer::click_in_view(const glm::dvec2& window_px, int button) {
    auto pick = pick_at(window_px);
    if (tools_.active(state_).click(*ctx_, pick, button)) return;
    if (button == 0) record_pick(window_px, false);
}

void Viewer::record_pick(const glm::dvec2& window_px, bool focus) {
    auto pick = pick_at(window_px);
    if (!pick) {
        if (focus) state_.log.info("double-click on a surface to centre the view there");
        return;
    }
    state_.last_pick = *pick;
    state_.picks.push_back(*pick);
    if (state_.picks.size() > 64) state_.picks.erase(state_.picks.begin());
    if (focus) state_.camera.focus(glm::vec3(pick->point));
    state_.log.info("pick " + format_mm(pick->point) + " on " + pick->object);
}

bool Viewer::busy_for_script() const {
    if (state_.load.running() || state_.load.has_result() || state_.jobs.any_pending() ||
        state_.run_whole_plan)
        return true;
    for (const auto& t : tools_.tools())
        if (t->busy(*ctx_)) return true;
    return false;
}

geo::Result<void> Viewer::execute(const ScriptCommand& cmd) {
    const auto& a = cmd.args;
    auto num = [&](std::size_t i) -> double {
        try {
            return std::stod(a.at(i));
        } catch (...) {
            return std::nan("");
        }
    };
    auto bad = [&](const std::string& why) {
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "script line " + std::to_string(cmd.line) + ": " + cmd.verb + ": " + why);
    };
    auto hover = [&](const glm::dvec2& p, bool down, bool pressed) {
        HoverEvent e;
        e.pick = pick_at(p);
        e.cursor = p;
        e.left_down = down;
        e.left_pressed = pressed;
        return tools_.active(state_).hover(*ctx_, e);
    };
    if (cmd.verb == "size") {
        const double w = num(0), h = num(1);
        if (!(w >= 64 && h >= 64 && w <= 8192 && h <= 8192)) return bad("size must be 64..8192");
        glfwSetWindowSize(window_, static_cast<int>(w), static_cast<int>(h));
        wait_frames_ = 3;
    } else if (cmd.verb == "open") {
        start_load(std::vector<fs::path>(a.begin(), a.end()));
    } else if (cmd.verb == "sample") {
        start_sample();
    } else if (cmd.verb == "view") {
        auto v = render::parse_named_view(a[0]);
        if (!v) return bad("unknown view '" + a[0] + "' (iso, occlusal, buccal, lingual, mesial, distal)");
        state_.camera.set_view(*v);
    } else if (cmd.verb == "fit") {
        fit();
    } else if (cmd.verb == "orbit") {
        const double y = num(0), p = num(1);
        if (!std::isfinite(y) || !std::isfinite(p)) return bad("expects two angles in degrees");
        state_.camera.orbit(glm::radians(static_cast<float>(y)), glm::radians(static_cast<float>(p)));
    } else if (cmd.verb == "zoom") {
        const double f = num(0);
        if (!(f > 0.01 && f < 100)) return bad("factor must be in (0.01, 100)");
        state_.camera.zoom(static_cast<float>(f));
    } else if (cmd.verb == "pick" || cmd.verb == "focus") {
        const double x = num(0), y = num(1);
        if (!std::isfinite(x) || !std::isfinite(y)) return bad("expects pixel coordinates X Y");
        if (cmd.verb == "focus") {
            record_pick({x, y}, true);
        } else {
            hover({x, y}, false, false);
            click_in_view({x, y}, 0);  // the active tool gets the click, as with the mouse
        }
    } else if (cmd.verb == "clip") {
        if (a[0] == "off") {
            state_.clip.enabled = false;
            return {};
        }
        const int axis = a[0] == "x" ? 0 : a[0] == "y" ? 1 : a[0] == "z" ? 2 : -1;
        if (axis < 0) return bad("expects off, x, y or z");
        state_.clip.enabled = true;
        state_.clip.axis = axis;
        if (a.size() > 1) {
            const double pos = num(1);
            if (!(pos >= 0 && pos <= 1)) return bad("position must be in [0, 1]");
            state_.clip.position = static_cast<float>(pos);
        }
        state_.clip.flip = a.size() > 2 && a[2] == "flip";
    } else if (cmd.verb == "visible" || cmd.verb == "opacity" || cmd.verb == "color") {
        ViewObject* o = state_.find(a[0]);
        if (!o) return bad("no object named '" + a[0] + "'");
        if (cmd.verb == "visible") {
            o->visible = a[1] != "0" && a[1] != "off" && a[1] != "false";
            state_.visibility[o->name] = o->visible;
        }
        if (cmd.verb == "opacity") {
            const double v = num(1);
            if (!(v >= 0 && v <= 1)) return bad("opacity must be in [0, 1]");
            o->material.opacity = static_cast<float>(v);
        }
        if (cmd.verb == "color") {
            glm::vec3 c(num(1), num(2), num(3));
            if (!(c.r >= 0 && c.r <= 1 && c.g >= 0 && c.g <= 1 && c.b >= 0 && c.b <= 1))
                return bad("colour components must be in [0, 1]");
            o->material.color = c;
        }
    } else if (cmd.verb == "screenshot") {
        auto r = screenshot_view(a[0]);
        if (!r) return r;
        state_.log.info("screenshot saved: " + a[0]);
    } else if (cmd.verb == "screenshot-window") {
        state_.queue(CommandKind::ScreenshotWindow, a[0]);  // taken after the UI is drawn
    } else if (cmd.verb == "state") {
        return geo::write_text_atomically(a[0], state_to_json(state_, tools_, *ctx_, window_size(), framebuffer_size()));
    } else if (cmd.verb == "wait") {
        const double n = num(0);
        if (!(n >= 0 && n <= 100000)) return bad("frame count must be 0..100000");
        wait_frames_ = static_cast<int>(n);
    } else if (cmd.verb == "tool") {
        if (!tools_.find(a[0])) {
            std::string keys;
            for (const auto& t : tools_.tools()) keys += std::string(keys.empty() ? "" : ", ") + t->key();
            return bad("unknown tool '" + a[0] + "' (" + keys + ")");
        }
        set_tool(a[0]);
    } else if (cmd.verb == "set") {
        const app::ParameterSpec* s = app::find_parameter(a[0]);
        if (!s) return bad("unknown parameter '" + a[0] + "' (see 'crownprep case params')");
        app::ParameterValues v = state_.plan.doc().parameters;
        if (auto ok = v.set(s->id, a[1]); !ok) return bad(ok.error().message);
        edit_document(state_, std::string("set ") + s->key, [&](app::Case& c) { c.parameters = v; });
    } else if (cmd.verb == "save") {
        if (a.empty() && state_.case_file.empty()) return bad("this scene has no case file yet: give a PATH");
        return save(a.empty() ? state_.case_file : fs::path(a[0]));
    } else if (cmd.verb == "undo") {
        undo(state_);
    } else if (cmd.verb == "redo") {
        redo(state_);
    } else if (cmd.verb == "run-all") {
        run_whole_plan(state_);
    } else if (cmd.verb == "drag") {
        const glm::dvec2 p0(num(0), num(1)), p1(num(2), num(3));
        if (!std::isfinite(p0.x + p0.y + p1.x + p1.y)) return bad("expects X0 Y0 X1 Y1 in window pixels");
        // Press on the handle, move in 8 steps, release: what a hand does, one event per step.
        if (!hover(p0, true, true)) return bad("no point to drag at (" + a[0] + ", " + a[1] + ")");
        for (int k = 1; k <= 8; ++k) {
            hover(p0 + (p1 - p0) * (k / 8.0), true, false);
            drive_plan(state_, tools_, *ctx_);  // the margin re-traces as it moves
        }
        hover(p1, false, false);
    } else if (cmd.verb == "right-click") {
        const glm::dvec2 p(num(0), num(1));
        if (!std::isfinite(p.x + p.y)) return bad("expects X Y in window pixels");
        hover(p, false, false);
        click_in_view(p, 1);
    } else if (cmd.verb == "quit") {
        quit_ = true;
    } else {
        const bool via_action = cmd.verb == "action";
        const std::string name = via_action ? a[0] : cmd.verb;
        return run_tool_action(name, std::vector<std::string>(a.begin() + (via_action ? 1 : 0), a.end()));
    }
    return {};
}

bool Viewer::run_script_step() {
    if (script_pos_ >= script_.size()) return false;
    if (busy_for_script()) return true;
    if (wait_frames_ > 0) {
        --wait_frames_;
        return true;
    }
    const ScriptCommand& cmd = script_[script_pos_++];
    try {
        auto r = execute(cmd);
        if (!r) {
            state_.log.error(r.error().message);
            std::fprintf(stderr, "crownprep gui: %s\n", r.error().message.c_str());
            script_failed_ = true;
        }
    } catch (const std::exception& e) {
        state_.log.error(std::string("script command failed: ") + e.what());
        script_failed_ = true;
    }
    return true;
}

// [SECTION] Mouse and keyboard

glm::ivec2 Viewer::framebuffer_size() const {
    int w = 1, h = 1;
    glfwGetFramebufferSize(window_, &w, &h);
    return {std::max(w, 1), std::max(h, 1)};
}

glm::ivec2 Viewer::window_size() const {
    int w = 1, h = 1;
    glfwGetWindowSize(window_, &w, &h);
    return {std::max(w, 1), std::max(h, 1)};
}

glm::dvec2 Viewer::window_to_framebuffer(const glm::dvec2& p) const {
    const glm::dvec2 ratio = glm::dvec2(framebuffer_size()) / glm::dvec2(window_size());
    return p * ratio;
}

void Viewer::handle_input() {
    ImGuiIO& io = ImGui::GetIO();
    const glm::dvec2 cursor(io.MousePos.x, io.MousePos.y);
    // The tool sees the cursor first: hovering a handle highlights it, pressing on one drags it.
    const bool in_view = !io.WantCaptureMouse || tool_holds_mouse_;
    if (in_view && (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f || ImGui::IsMouseClicked(0) || tool_holds_mouse_)) {
        HoverEvent e;
        e.pick = pick_at(cursor);
        e.cursor = cursor;
        e.left_down = ImGui::IsMouseDown(0);
        e.left_pressed = ImGui::IsMouseClicked(0);
        tool_holds_mouse_ = tools_.active(state_).hover(*ctx_, e);
    }
    for (int b = 0; b < 3; ++b)
        if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && !tool_holds_mouse_) {
            drag_in_view_ = true;
            drag_button_ = b;
        }
    if (drag_in_view_ && drag_button_ >= 0) {
        const ImVec2 d = io.MouseDelta;
        const bool dragging = io.MouseDragMaxDistanceSqr[drag_button_] > 9.0f;
        if (dragging && (d.x != 0.0f || d.y != 0.0f)) {
            if (drag_button_ == 0 && !io.KeyShift) state_.camera.orbit(-0.008f * d.x, -0.008f * d.y);
            else state_.camera.pan(d.x, d.y, static_cast<float>(window_size().y));
        }
        if (ImGui::IsMouseReleased(drag_button_)) {
            if ((drag_button_ == 0 || drag_button_ == 1) && !dragging) click_in_view(cursor, drag_button_);
            drag_in_view_ = false;
            drag_button_ = -1;
        }
    }
    if (!io.WantCaptureMouse && io.MouseWheel != 0.0f) state_.camera.zoom(std::pow(0.88f, io.MouseWheel));
    if (ImGui::IsMouseDoubleClicked(0) && !io.WantCaptureMouse && !tool_holds_mouse_) record_pick(cursor, true);
    if (!io.WantCaptureKeyboard) {
#if IMGUI_VERSION_NUM >= 18700
        auto pressed = [](ImGuiKey k) { return ImGui::IsKeyPressed(k, false); };
        const bool key_f = pressed(ImGuiKey_F), key_f12 = pressed(ImGuiKey_F12), key_s = pressed(ImGuiKey_S),
                   key_z = pressed(ImGuiKey_Z), key_y = pressed(ImGuiKey_Y);
#else
        auto pressed = [](int k) { return ImGui::IsKeyPressed(k, false); };
        const bool key_f = pressed(GLFW_KEY_F), key_f12 = pressed(GLFW_KEY_F12), key_s = pressed(GLFW_KEY_S),
                   key_z = pressed(GLFW_KEY_Z), key_y = pressed(GLFW_KEY_Y);
#endif
        if (io.KeyCtrl) {
            if (key_s) state_.queue(CommandKind::Save);
            if (key_z) state_.queue(io.KeyShift ? CommandKind::Redo : CommandKind::Undo);
            if (key_y) state_.queue(CommandKind::Redo);
        } else if (key_f) {
            state_.queue(CommandKind::Fit);
        }
        if (key_f12) {
            char name[64];
            std::time_t now = std::time(nullptr);
            std::strftime(name, sizeof name, "crownprep-%Y%m%d-%H%M%S.png", std::localtime(&now));
            state_.queue(CommandKind::Screenshot, name);
        }
    }
}

// [SECTION] The frame loop

void Viewer::frame() {
    const bool scripted = script_pos_ < script_.size();
    const bool animating = state_.playback.playing();
    const bool busy = (scripted && !busy_for_script()) || drag_in_view_ || state_.load.has_result() || animating ||
                      tool_holds_mouse_;
    if (busy) glfwPollEvents();
    // A worker is computing: redraw the progress ~10 times a second and leave it the CPU.
    else if (state_.load.running() || state_.jobs.any_running()) glfwWaitEventsTimeout(0.1);
    else glfwWaitEventsTimeout(0.25);  // idle: no busy loop, still wakes for input at once

    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - last_frame_).count();
    last_frame_ = now;

    adopt_load_result();
    // The plan: finished jobs stored, stale stages restarted, tools follow, the scene follows.
    drive_plan(state_, tools_, *ctx_);
    state_.playback.update(dt);
    if (activated_tool_ != state_.active_tool) {
        activated_tool_ = state_.active_tool;
        tools_.active(state_).activate(*ctx_);
    }
    const Eigen::Vector3d up = state_.plan.occlusal();
    if (!up.isApprox(camera_frame_up_)) {
        camera_frame_up_ = up;
        state_.camera.set_frame(glm::vec3(up.x(), up.y(), up.z()), glm::vec3(1, 0, 0));
    }
    sync_scene(state_, state_.ct_placement_override ? &*state_.ct_placement_override : nullptr);
    for (const auto& t : tools_.tools()) t->update(*ctx_);
    if (fit_pending_ && !state_.objects.empty()) {
        fit_pending_ = false;
        // A saved case comes back as it was looked at; anything else opens on the iso view.
        if (!state_.plan.doc().view.has_camera) {
            state_.camera.set_view(render::NamedView::Iso);
            fit();
        }
    }

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    handle_input();
    sidebar_panel(state_, layout_);
    plan_panel(state_, tools_, *ctx_, layout_);
    for (const auto& t : tools_.tools()) t->overlay(*ctx_);
    status_bar(state_, layout_);
    log_panel(state_, layout_);
    progress_overlay(state_, layout_);
    if (recovered_) {
        const RecoveryChoice c = recovery_banner(recovered_label_, layout_);
        if (c == RecoveryChoice::Restore) {
            edit_document(state_, "restore the recovered changes", [&](app::Case& doc) { doc = *recovered_; });
            state_.log.info("restored the recovered changes");
        }
        if (c != RecoveryChoice::Undecided) {
            recovered_.reset();
            remove_recovery(state_.case_file);
        }
    }
    const CloseChoice close = close_dialog(state_, ask_close_);
    ask_close_ = false;
    if (close == CloseChoice::Save && save(state_.case_file)) quit_ = true;
    if (close == CloseChoice::Discard) {
        discard_confirmed_ = true;
        if (!state_.case_file.empty()) remove_recovery(state_.case_file);
        quit_ = true;
    }
    ImGui::Render();

    // Window screenshots must see this frame's UI: run them after drawing.
    std::vector<UiCommand> after_draw;
    auto defer_window_screenshots = [&] {
        for (auto it = state_.pending.begin(); it != state_.pending.end();) {
            if (it->kind == CommandKind::ScreenshotWindow) {
                after_draw.push_back(*it);
                it = state_.pending.erase(it);
            } else {
                ++it;
            }
        }
    };
    defer_window_screenshots();
    run_commands();
    run_script_step();
    defer_window_screenshots();
    autosave();

    char title[512];
    std::snprintf(title, sizeof title, "crownprep - %s%s", state_.has_case ? state_.plan.doc().name.c_str() : "no case",
                  state_.modified() ? "  (unsaved)" : "");
    if (title_ != title) {
        title_ = title;
        glfwSetWindowTitle(window_, title);
    }

    const glm::ivec2 fb = framebuffer_size();
    if (!view_fb_) {
        auto f = render::gl::Framebuffer::create(fb.x, fb.y, 4);
        if (f) view_fb_ = std::move(*f);
        else state_.log.error(f.error().message);
    } else if (auto r = view_fb_->resize(fb.x, fb.y); !r) {
        state_.log.error(r.error().message);
    }
    if (view_fb_) {
        view_fb_->bind_for_drawing();
        renderer_->draw(snapshot(), fb);
        view_fb_->blit_to(0, fb.x, fb.y);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb.x, fb.y);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    for (const auto& cmd : after_draw) {
        auto r = screenshot_window(cmd.arg);
        if (r) state_.log.info("window screenshot saved: " + cmd.arg);
        else {
            state_.log.error(r.error().message);
            script_failed_ = true;
        }
    }
    glfwSwapBuffers(window_);

    state_.frame_ms = static_cast<float>(1000.0 * dt);
    if (dt > 0) state_.fps = state_.fps == 0.0f ? static_cast<float>(1.0 / dt) : 0.9f * state_.fps + 0.1f / static_cast<float>(dt);
}

int Viewer::run() {
    if (!init_window()) return cli::kExitFailure;
    init_imgui();
    auto renderer = render::Renderer::create();
    if (!renderer) {
        std::fprintf(stderr, "crownprep gui: %s\n", renderer.error().message.c_str());
        return cli::kExitFailure;
    }
    renderer_ = std::move(*renderer);
    ctx_ = std::make_unique<ToolContext>(state_, *images_);
    ctx_->screen_of = [this](const Eigen::Vector3d& p) { return window_of(p); };
    ctx_->pick_at = [this](const glm::dvec2& p) { return pick_at(p); };
    state_.log.info("OpenGL: " + render::gl::context_description());
    state_.camera.set_view(render::NamedView::Iso);
    if (!options_.open.empty()) start_load(options_.open);
    else if (options_.open_sample) start_sample();

    while (!quit_ && !glfwWindowShouldClose(window_)) frame();
    if (!state_.modified() && !state_.case_file.empty()) remove_recovery(state_.case_file);
    state_.load.cancel_and_join();
    return script_failed_ ? cli::kExitFailure : cli::kExitOk;
}

}  // namespace

int run_viewer(const ViewerOptions& options) {
    Viewer viewer(options);
    return viewer.run();
}

}  // namespace crownprep::gui
