#include "app/gui/plan_view.h"

#include <glm/gtc/quaternion.hpp>

#include <cstdlib>
#include <cinttypes>

#include "app/case/pipeline.h"
#include "app/case/stages.h"
#include "app/gui/tools/tool.h"
#include "geometry/io/atomic_file.h"

namespace crownprep::gui {

namespace fs = std::filesystem;
using app::StageId;

namespace {

// [SECTION] Which outputs the scene shows

struct ObjectSpec {
    const char* name;
    StageId stage;
    app::MeshPtr (*mesh)(const app::Plan&);
    glm::vec3 color;
    bool soft_tissue;
    bool ct_frame;
    bool visible;                       ///< when it first appears
    std::vector<const char*> hides;     ///< objects it hides when it first appears
};

const glm::vec3 kCrownTone(0.96f, 0.86f, 0.62f);
const glm::vec3 kRootTone(0.80f, 0.66f, 0.52f);
const glm::vec3 kPulpTone(0.86f, 0.33f, 0.33f);
/// Cut dentine reads warmer and less glossy than enamel: the prepared tooth stands out from the
/// translucent original around it.
const glm::vec3 kPreparedTone(0.91f, 0.78f, 0.55f);

const std::vector<ObjectSpec>& object_specs() {
    static const std::vector<ObjectSpec> specs = {
        {kScanObject, StageId::Scan,
         [](const app::Plan& p) { auto o = p.output<app::ScanOutput>(); return o ? o->mesh : nullptr; },
         render::kModelStone, true, false, true, {}},
        {kCtToothObject, StageId::CtTooth,
         [](const app::Plan& p) { auto o = p.output<app::CtToothOutput>(); return o ? o->tooth : nullptr; },
         render::kEnamelIvory, false, true, true, {}},
        {kCtPulpObject, StageId::CtTooth,
         [](const app::Plan& p) { auto o = p.output<app::CtToothOutput>(); return o ? o->pulp : nullptr; },
         kPulpTone, false, true, false, {}},
        {kScanCrownObject, StageId::ScanCrown,
         [](const app::Plan& p) { auto o = p.output<app::ScanCrownOutput>(); return o ? o->crown : nullptr; },
         kCrownTone, false, false, true, {kScanObject}},
        {kGingivaObject, StageId::ScanCrown,
         [](const app::Plan& p) { auto o = p.output<app::ScanCrownOutput>(); return o ? o->gingiva : nullptr; },
         render::kGumPink, true, false, true, {}},
        {kFusedObject, StageId::Fusion,
         [](const app::Plan& p) { auto o = p.output<app::FusionOutput>(); return o ? o->tooth : nullptr; },
         render::kEnamelIvory, false, false, true, {kCtToothObject}},
        {kPulpObject, StageId::Fusion,
         [](const app::Plan& p) { auto o = p.output<app::FusionOutput>(); return o ? o->pulp : nullptr; },
         kPulpTone, false, false, false, {}},
        {kClinicalCrownObject, StageId::ClinicalCrown,
         [](const app::Plan& p) { auto o = p.output<app::ClinicalCrownOutput>(); return o ? o->crown : nullptr; },
         kCrownTone, false, false, false, {}},
        {kRootObject, StageId::ClinicalCrown,
         [](const app::Plan& p) { auto o = p.output<app::ClinicalCrownOutput>(); return o ? o->root : nullptr; },
         kRootTone, false, false, false, {}},
        {kPreparationObject, StageId::Preparation,
         [](const app::Plan& p) { auto o = p.output<app::PreparationOutput>(); return o ? o->tooth : nullptr; },
         kPreparedTone, false, false, true, {kClinicalCrownObject, kRootObject, kScanCrownObject}},
        {kAblationObject, StageId::Ablation,
         [](const app::Plan& p) { auto o = p.output<app::AblationOutput>(); return o ? o->surface : nullptr; },
         kPreparedTone, false, false, false, {}},
    };
    return specs;
}

ViewObject make_object(const ObjectSpec& spec, const app::MeshPtr& mesh,
                       std::shared_ptr<const DisplayMesh> display, std::uint64_t revision) {
    ViewObject o;
    o.name = spec.name;
    o.mesh = mesh;
    o.display = std::move(display);
    o.gpu = std::make_unique<render::MeshRenderable>(*o.display->gpu);
    o.material.color = spec.color;
    o.soft_tissue = spec.soft_tissue;
    o.material.gloss = spec.soft_tissue ? 0.35f : 0.62f;
    o.material.specular = spec.soft_tissue ? 0.22f : 0.50f;
    o.num_vertices = o.display->gpu->num_vertices();
    o.num_triangles = o.display->gpu->num_triangles();
    o.bounds = o.display->bounds;
    o.stage = spec.stage;
    o.revision = revision;
    return o;
}

/// What the saved case holds of each output: the inputs it was computed from (0: none).
std::array<std::uint64_t, app::kStageCount> saved_inputs(const app::Plan& plan) {
    std::array<std::uint64_t, app::kStageCount> r{};
    for (StageId s : app::all_stages()) r[app::index(s)] = plan.has(s) ? plan.slot(s).input_id : 0;
    return r;
}

}  // namespace

// [SECTION] The scene as a view of the plan

void sync_scene(AppState& state, const Eigen::Isometry3d* ct_placement) {
    const app::Plan& plan = state.plan;
    const Eigen::Isometry3d ct_to_scan = ct_placement ? *ct_placement : plan.frames().ct_to_scan;
    for (const ObjectSpec& spec : object_specs()) {
        const app::MeshPtr mesh = spec.mesh(plan);
        ViewObject* o = state.find(spec.name);
        if (!mesh) {
            if (o && o->stage)
                std::erase_if(state.objects, [&](const ViewObject& x) { return x.name == spec.name; });
            continue;
        }
        if (!o || o->mesh != mesh) {
            const bool first = o == nullptr;
            const bool was_visible = o ? o->visible : spec.visible;
            ViewObject fresh = make_object(spec, mesh, state.display_cache.get(mesh),
                                           plan.slot(spec.stage).revision);
            fresh.visible = was_visible;
            if (first) {
                auto it = state.visibility.find(spec.name);
                fresh.visible = it != state.visibility.end() ? it->second : spec.visible;
                for (const char* other : spec.hides)
                    if (ViewObject* h = state.find(other); h && !state.visibility.count(other))
                        h->visible = false;
                state.objects.push_back(std::move(fresh));
            } else {
                *o = std::move(fresh);
            }
            o = state.find(spec.name);
        }
        o->to_world = spec.ct_frame ? ct_to_scan : Eigen::Isometry3d::Identity();
    }
    state.display_cache.prune();
}

// [SECTION] Jobs and the stages that follow by themselves

void drive_plan(AppState& state, ToolSet& tools, ToolContext& ctx) {
    app::Plan& plan = state.plan;
    for (FinishedStage& done : state.jobs.collect()) {
        const StageId s = done.run.stage;
        const std::size_t i = app::index(s);
        if (!done.value) {
            if (done.value.error().code == geo::ErrorCode::Cancelled) continue;
            state.failed_input[i] = done.run.input_id;
            state.stage_error[i] = done.value.error().message;
            state.log.error(done.value.error().message);
            continue;
        }
        if (plan.expected_input_id(s) != done.run.input_id) continue;  // inputs moved on
        for (auto& [mesh, display] : done.display) state.display_cache.put(mesh, display);
        const app::PlanSnapshot before = done.record_undo ? plan.snapshot() : app::PlanSnapshot{};
        plan.store(s, std::move(*done.value), done.run.input_id, done.seconds, done.warnings);
        if (done.record_undo) state.history.record(done.label, before, plan.snapshot());
        state.stage_error[i].clear();
        state.failed_input[i] = 0;
        char text[160];
        std::snprintf(text, sizeof text, "%s: done in %.2f s", app::stage_title(s), done.seconds);
        state.log.info(text);
        for (const auto& w : done.warnings) state.log.warn(std::string(app::stage_title(s)) + ": " + w);
        for (const auto& t : tools.tools()) t->on_stored(ctx, s);
    }
    // Stale stages that follow by themselves: loaders and quick ones always, the others once they
    // were computed (auto-follow) or while the whole plan is being brought up to date, each when
    // everything it reads is current.
    bool moving = false;  // a stage of the plan ran, started or is still running
    std::string stopped;  // the first stale stage that cannot run, and why
    const auto stop_at = [&](StageId s, const std::string& why) {
        if (state.run_whole_plan && stopped.empty())
            stopped = std::string(app::stage_title(s)) + ": " + why;
    };
    for (StageId s : app::all_stages()) {
        if (!plan.stale(s)) continue;
        const std::size_t i = app::index(s);
        const app::StageDef& def = app::stage_def(s);
        if (!(def.auto_run || state.run_whole_plan || (state.auto_follow && plan.has(s)))) continue;
        const app::ContentId expected = plan.expected_input_id(s);
        if (state.failed_input[i] == expected) {
            stop_at(s, state.stage_error[i]);
            continue;
        }
        if (auto r = state.jobs.running_input(s); r && *r == expected) {
            moving = true;
            continue;
        }
        bool ready = true;
        for (StageId u : plan.upstream(s))
            if (plan.stale(u)) ready = false;
        if (!ready) continue;
        auto run = def.prepare(plan);
        if (!run) {
            // Not possible yet (a pick or an input missing): the tool panels say what to do.
            if (run.error().code != geo::ErrorCode::NotFound && run.error().code != geo::ErrorCode::Unsupported) {
                state.failed_input[i] = expected;
                state.stage_error[i] = run.error().message;
            }
            stop_at(s, run.error().message);
            continue;
        }
        moving = true;
        if (def.inline_run) {
            if (auto ok = app::run_and_store(plan, std::move(*run)); !ok) {
                state.failed_input[i] = expected;
                state.stage_error[i] = ok.error().message;
            } else {
                state.stage_error[i].clear();
                for (const auto& t : tools.tools()) t->on_stored(ctx, s);
            }
        } else {
            state.jobs.start(std::move(*run), std::string("Updating ") + app::stage_title(s), false);
        }
    }
    // The whole plan ends when nothing of it moves any more (a finished job is stored first).
    if (state.run_whole_plan && !moving && !state.jobs.any_pending()) {
        state.run_whole_plan = false;
        if (stopped.empty())
            state.log.info("the plan is up to date: every stage is current");
        else
            state.log.warn("bringing the plan up to date stopped at " + stopped);
    }
}

void run_whole_plan(AppState& state) {
    state.failed_input.fill(0);
    state.run_whole_plan = true;
    state.log.info("bringing the plan up to date: every stale stage, in order");
}

geo::Result<void> run_stage_now(AppState& state, StageId s, const std::string& label) {
    app::Plan& plan = state.plan;
    auto run = app::stage_def(s).prepare(plan);
    if (!run) {
        state.log.warn(run.error().message);
        return run.error();
    }
    state.failed_input[app::index(s)] = 0;
    if (app::stage_def(s).inline_run) {
        const app::PlanSnapshot before = plan.snapshot();
        auto ok = app::run_and_store(plan, std::move(*run));
        if (!ok) {
            state.log.error(ok.error().message);
            return ok.error();
        }
        state.history.record(label, before, plan.snapshot());
        return {};
    }
    state.log.info(label + " ...");
    state.jobs.start(std::move(*run), label, true);
    return {};
}

void edit_document(AppState& state, const std::string& label,
                   const std::function<void(app::Case&)>& change) {
    const app::PlanSnapshot before = state.plan.snapshot();
    state.plan.edit(change);
    state.history.record(label, before, state.plan.snapshot());
}

bool undo(AppState& state) {
    auto label = state.history.undo(state.plan);
    if (!label) {
        state.log.info("nothing to undo");
        return false;
    }
    state.log.info("undo: " + *label);
    return true;
}

bool redo(AppState& state) {
    auto label = state.history.redo(state.plan);
    if (!label) {
        state.log.info("nothing to redo");
        return false;
    }
    state.log.info("redo: " + *label);
    return true;
}

// [SECTION] Opening and saving

void adopt_plan(AppState& state, app::Plan plan, const fs::path& case_file) {
    state.jobs.cancel_all();
    state.playback.stop();
    std::erase_if(state.objects, [](const ViewObject& o) { return o.stage.has_value(); });
    state.plan = std::move(plan);
    state.history.clear();
    state.case_file = case_file;
    state.has_case = !case_file.empty();
    state.saved_doc = state.plan.doc();
    state.saved_revisions = saved_inputs(state.plan);
    state.failed_input.fill(0);
    for (auto& e : state.stage_error) e.clear();
    const app::CaseView& view = state.plan.doc().view;
    state.visibility = view.visible;
    state.active_tool = view.tool.empty() ? "view" : view.tool;
    const Eigen::Vector3d up = state.plan.occlusal();
    state.camera.set_frame(glm::vec3(up.x(), up.y(), up.z()), glm::vec3(1, 0, 0));
    if (view.has_camera) {
        state.camera.set_target(glm::vec3(view.target[0], view.target[1], view.target[2]));
        state.camera.set_distance(static_cast<float>(view.distance_mm));
        state.camera.set_orientation(glm::quat(static_cast<float>(view.orientation[0]),
                                               static_cast<float>(view.orientation[1]),
                                               static_cast<float>(view.orientation[2]),
                                               static_cast<float>(view.orientation[3])));
    }
}

geo::Result<void> save_case_file(AppState& state, const fs::path& file_in) {
    std::error_code ec;
    const fs::path file = fs::absolute(file_in, ec).lexically_normal();
    const fs::path old_dir = state.case_file.empty() ? fs::path() : state.case_file.parent_path();
    state.plan.edit([&](app::Case& c) {
        const auto& cam = state.camera;
        c.view.has_camera = true;
        c.view.target = {cam.target().x, cam.target().y, cam.target().z};
        c.view.distance_mm = cam.distance();
        const glm::quat q = cam.orientation();
        c.view.orientation = {q.w, q.x, q.y, q.z};
        c.view.tool = state.active_tool;
        c.view.visible.clear();
        for (const auto& o : state.objects)
            if (o.stage) c.view.visible[o.name] = o.visible;
        // Save As into another folder: the results go beside the new case file.
        if (file.parent_path() != old_dir) {
            fs::path rel = old_dir.empty() ? fs::path("out") : c.outputs.dir.lexically_relative(old_dir);
            if (rel.empty() || *rel.begin() == "..") rel = "out";
            c.outputs.dir = file.parent_path() / rel;
        }
    });
    if (auto ok = app::save_plan(state.plan, file); !ok) return ok;
    if (!state.case_file.empty() && state.case_file != file) remove_recovery(state.case_file);
    remove_recovery(file);
    state.case_file = file;
    state.has_case = true;
    state.saved_doc = state.plan.doc();
    state.saved_revisions = saved_inputs(state.plan);
    state.log.info("saved " + file.string() + " (results in " + state.plan.doc().outputs.dir.string() + ")");
    return {};
}

bool AppState::modified() const {
    app::Case a = plan.doc(), b = saved_doc;
    a.view = b.view = app::CaseView{};  // looking around is not an edit
    if (!a.same_document(b)) return true;
    // A result the user made (a stage run by hand) that the saved case does not hold; outputs the
    // window recomputes by itself from unchanged inputs (the scan read again, the margin traced
    // again) are no change.
    for (StageId s : app::all_stages()) {
        if (app::stage_def(s).auto_run) continue;
        const std::uint64_t now = plan.has(s) ? plan.slot(s).input_id : 0;
        if (now != saved_revisions[app::index(s)]) return true;
    }
    return false;
}

const char* stage_status(const AppState& state, StageId s) {
    if (state.jobs.running(s)) return "running";
    if (!state.stage_error[app::index(s)].empty() && state.plan.stale(s)) return "failed";
    if (!state.plan.has(s)) return "-";
    return state.plan.stale(s) ? "stale" : "current";
}

fs::path recovery_file(const fs::path& case_file) {
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    fs::path base = xdg && *xdg ? fs::path(xdg) : fs::path(home ? home : "/tmp") / ".cache";
    char name[32];
    std::snprintf(name, sizeof name, "%016" PRIx64 ".json",
                  app::hash_text(fs::absolute(case_file).lexically_normal().string()));
    return base / "crownprep" / "recovery" / name;
}

geo::Result<void> write_recovery(const AppState& state) {
    if (state.case_file.empty()) return {};
    const fs::path file = recovery_file(state.case_file);
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    nlohmann::json j = nlohmann::json::parse(app::case_to_json(state.plan.doc(), state.case_file.parent_path()));
    j["recovery_of"] = state.case_file.string();
    return geo::write_text_atomically(file, j.dump(2) + "\n");
}

void remove_recovery(const fs::path& case_file) {
    std::error_code ec;
    fs::remove(recovery_file(case_file), ec);
}

}  // namespace crownprep::gui
