// `crownprep gui` (the window) and `crownprep render` (offscreen PNG, no display needed).
#include "app/gui/gui_commands.h"

#include <epoxy/gl.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "app/cli/args.h"
#include "app/gui/gl_context.h"
#include "app/gui/image_file.h"
#include "app/gui/load_job.h"
#include "app/gui/plan_view.h"
#include "app/gui/script.h"
#include "app/gui/tools/tool.h"
#include "app/gui/viewer.h"
#include "app/case/stages.h"
#include "render/renderer.h"

namespace crownprep::gui {

namespace fs = std::filesystem;

namespace {

constexpr const char* kGuiHelp =
    "usage: crownprep gui [CASE.json | MESH...] [options]\n"
    "\n"
    "Opens the viewer (no argument: the built-in sample case).\n"
    "  mouse: left-drag orbit, right/middle-drag or shift-drag pan, wheel zoom,\n"
    "         click pick a surface point, double-click centre on it\n"
    "  keys:  F fit, F12 screenshot, Ctrl+S save, Ctrl+Z undo, Ctrl+Shift+Z (Ctrl+Y) redo\n"
    "\n"
    "scripted mode (tests, documentation):\n"
    "  --script FILE          run the commands in FILE, one per frame (see below)\n"
    "  --size WxH             window size (default 1600x1000)\n"
    "  --view NAME            iso|occlusal|buccal|lingual|mesial|distal\n"
    "  --pick X,Y             pick at window pixel X,Y\n"
    "  --frames N             frames to wait before the screenshot (default 2)\n"
    "  --screenshot OUT.png   3D view to PNG;  --screenshot-window OUT.png  whole window\n"
    "  --state-out FILE.json  reached state: objects, picks (mm), camera, log, stages, tools\n"
    "  --quit                 close when done (exit 0, or 3 if a command failed)\n"
    "\n";

constexpr const char* kRenderHelp =
    "usage: crownprep render CASE.json|MESH... --out PNG [--size WxH] [--view NAME] [--samples N]\n"
    "\n"
    "Draws the scene offscreen (EGL; no display needed) and writes a PNG atomically.\n"
    "  --size WxH     image size in pixels (default 1600x1000)\n"
    "  --view NAME    iso|occlusal|buccal|lingual|mesial|distal (default iso)\n"
    "  --samples N    MSAA samples (default 8)\n"
    "  --all          show every mesh of a case (default: the scan only)\n"
    "Exit codes: 0 ok, 1 usage error, 2 bad input, 3 failure.\n";

bool parse_size(const std::string& text, int& w, int& h) {
    char x = 0;
    std::istringstream in(text);
    if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || !in.eof()) return false;
    return w >= 16 && h >= 16 && w <= 16384 && h <= 16384;
}

}  // namespace

int gui_command(const cli::Args& args) {
    auto parsed = cli::parse_args(args, {"--script", "--size", "--view", "--pick", "--frames", "--screenshot",
                                         "--screenshot-window", "--state-out"},
                                  {"--quit", "--help", "-h"});
    if (!parsed) return cli::fail("gui", parsed.error().message + " (try --help)", cli::kExitUsage);
    const auto& p = *parsed;
    if (p.has("--help") || p.has("-h")) {
        std::fputs(kGuiHelp, stdout);
        std::fputs(script_help(ToolSet()).c_str(), stdout);
        return cli::kExitOk;
    }
    ViewerOptions options;
    for (const auto& s : p.positional) options.open.emplace_back(s);
    options.open_sample = options.open.empty();

    if (auto file = p.get("--script")) {
        std::ifstream in(*file);
        if (!in) return cli::fail("gui", "cannot read script '" + *file + "'", cli::kExitBadInput);
        std::stringstream text;
        text << in.rdbuf();
        auto script = parse_script(text.str(), *file, ToolSet());
        if (!script) return cli::fail("gui", script.error().message, cli::kExitUsage);
        options.script = std::move(*script);
        // A script that opens something itself decides what is shown.
        for (const auto& c : options.script)
            if (c.verb == "open" || c.verb == "sample") options.open_sample = false;
    }
    auto add = [&](std::string verb, std::vector<std::string> a = {}) {
        options.script.push_back({std::move(verb), std::move(a), 0});
    };
    if (auto s = p.get("--size")) {
        int w = 0, h = 0;
        if (!parse_size(*s, w, h)) return cli::fail("gui", "--size expects WxH, e.g. 1600x1000", cli::kExitUsage);
        options.width = w;
        options.height = h;
    }
    if (auto v = p.get("--view")) {
        if (!render::parse_named_view(*v))
            return cli::fail("gui", "--view: unknown view '" + *v + "'", cli::kExitUsage);
        add("view", {*v});
    }
    std::string frames = "2";
    if (auto f = p.get("--frames")) {
        auto n = cli::parse_count(*f, "--frames");
        if (!n) return cli::fail("gui", n.error().message, cli::kExitUsage);
        frames = std::to_string(*n);
    }
    {
        std::vector<std::pair<std::string, fs::path>> inputs;
        for (const auto& s : p.positional) inputs.emplace_back("'" + s + "'", s);
        if (auto s = p.get("--script")) inputs.emplace_back("--script", *s);
        std::vector<std::pair<std::string, fs::path>> outputs;
        for (const char* flag : {"--screenshot", "--screenshot-window", "--state-out"})
            if (auto o = p.get(flag)) outputs.emplace_back(flag, *o);
        if (auto ok = cli::check_outputs(outputs, inputs); !ok) return cli::fail("gui", ok.error());
    }
    const bool any_output = p.has("--pick") || p.has("--screenshot") || p.has("--screenshot-window") ||
                            p.has("--state-out") || p.has("--quit");
    if (any_output) add("wait", {frames});
    if (auto pk = p.get("--pick")) {
        auto comma = pk->find(',');
        if (comma == std::string::npos) return cli::fail("gui", "--pick expects X,Y", cli::kExitUsage);
        add("pick", {pk->substr(0, comma), pk->substr(comma + 1)});
    }
    if (auto s = p.get("--screenshot")) add("screenshot", {*s});
    if (auto s = p.get("--screenshot-window")) {
        add("screenshot-window", {*s});
        add("wait", {"1"});
    }
    if (auto s = p.get("--state-out")) add("state", {*s});
    if (p.has("--quit")) add("quit");
    return run_viewer(options);
}

int render_command(const cli::Args& args) {
    auto parsed = cli::parse_args(args, {"--out", "--size", "--view", "--samples"}, {"--help", "-h", "--all"});
    if (!parsed) return cli::fail("render", parsed.error().message + " (try --help)", cli::kExitUsage);
    const auto& p = *parsed;
    if (p.has("--help") || p.has("-h")) {
        std::fputs(kRenderHelp, stdout);
        return cli::kExitOk;
    }
    auto out = p.get("--out");
    if (!out || out->empty()) return cli::fail("render", "--out PNG is required (try --help)", cli::kExitUsage);
    if (p.positional.empty()) return cli::fail("render", "give a CASE.json or mesh files (try --help)", cli::kExitUsage);
    {
        std::vector<std::pair<std::string, fs::path>> inputs;
        for (const auto& s : p.positional) inputs.emplace_back("'" + s + "'", s);
        if (auto ok = cli::check_outputs({{"--out", *out}}, inputs); !ok) return cli::fail("render", ok.error());
    }
    int w = 1600, h = 1000;
    if (auto s = p.get("--size"); s && !parse_size(*s, w, h))
        return cli::fail("render", "--size expects WxH with 16..16384, e.g. 1600x1000", cli::kExitUsage);
    render::NamedView view = render::NamedView::Iso;
    if (auto v = p.get("--view")) {
        auto nv = render::parse_named_view(*v);
        if (!nv) return cli::fail("render", "--view: unknown view '" + *v + "' (iso, occlusal, buccal, lingual, mesial, distal)", cli::kExitUsage);
        view = *nv;
    }
    int samples = 8;
    if (auto s = p.get("--samples")) {
        auto n = cli::parse_count(*s, "--samples");
        if (!n || *n > 32) return cli::fail("render", "--samples expects 0..32", cli::kExitUsage);
        samples = static_cast<int>(*n);
    }

    std::vector<fs::path> paths(p.positional.begin(), p.positional.end());
    auto loaded = load_paths(paths);
    if (!loaded) return cli::fail("render", loaded.error());
    for (const auto& warning : loaded->report.warnings) std::fprintf(stderr, "crownprep render: warning: %s\n", warning.c_str());
    struct Item {
        std::shared_ptr<const DisplayMesh> display;
        glm::vec3 color;
        bool soft;
        bool visible;
    };
    std::vector<Item> items;
    if (loaded->plan) {
        // A case: its scan (read by the scan stage) and, with --all, every saved result too.
        AppState st;
        st.plan = std::move(*loaded->plan);
        if (auto run = app::stage_def(app::StageId::Scan).prepare(st.plan); run)
            if (auto ok = app::run_and_store(st.plan, std::move(*run)); !ok) return cli::fail("render", ok.error());
        sync_scene(st);
        for (const auto& o : st.objects)
            items.push_back({o.display, o.material.color, o.soft_tissue, o.name == kScanObject || p.has("--all")});
    }
    for (const auto& o : loaded->objects) items.push_back({o.display, o.color, o.is_soft_tissue, !loaded->plan || p.has("--all")});

    auto context = OffscreenContext::create();
    if (!context) return cli::fail("render", context.error().message, cli::kExitFailure);
    auto renderer = render::Renderer::create();
    if (!renderer) return cli::fail("render", renderer.error().message, cli::kExitFailure);

    std::vector<std::unique_ptr<render::MeshRenderable>> meshes;
    render::RenderScene scene;
    geo::BoundingBox bounds;
    for (const auto& it : items) {
        render::DrawObject d;
        d.visible = it.visible;
        d.material.color = it.color;
        d.material.gloss = it.soft ? 0.35f : 0.62f;
        d.material.specular = it.soft ? 0.22f : 0.50f;
        if (d.visible) bounds.extend(it.display->bounds);
        meshes.push_back(std::make_unique<render::MeshRenderable>(*it.display->gpu));
        d.mesh = meshes.back().get();
        scene.objects.push_back(d);
    }
    scene.camera.set_view(view);
    const Eigen::Vector3d c = bounds.center();
    scene.camera.fit(glm::vec3(c.x(), c.y(), c.z()), static_cast<float>(0.5 * bounds.size().norm()));
    auto pixels = (*renderer)->render_rgba(scene, {w, h}, samples);
    if (!pixels) return cli::fail("render", pixels.error().message, cli::kExitFailure);
    if (auto r = write_png(*out, *pixels, w, h); !r) return cli::fail("render", r.error().message, cli::exit_code_for(r.error()));
    meshes.clear();
    renderer->reset();
    std::printf("%s\n", out->c_str());
    return cli::kExitOk;
}

}  // namespace crownprep::gui
