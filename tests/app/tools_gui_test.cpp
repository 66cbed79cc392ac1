// The window's logic without a window: the tools' clicks, hovers and drags edit the plan in the
// frames their types name, each edit one undo step; the scene follows the plan; the stage runner
// keeps the latest run; the playback clock.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "app/case/pipeline.h"
#include "app/case/stages.h"
#include "app/gui/plan_view.h"
#include "app/gui/playback.h"
#include "app/gui/tools/tool.h"
#include "fixtures/fixtures.h"

namespace app = crownprep::app;
namespace geo = crownprep::geo;
namespace gui = crownprep::gui;
using app::StageId;

namespace {

class NoImages final : public gui::GpuImages {
  public:
    unsigned texture(const std::string&, const gui::ImageRgba&, std::uint64_t) override { return 0; }
    unsigned volume_texture(const geo::Volume&, glm::ivec3&, int&) override { return 0; }
};

/// The sample case computed up to `until` once per process.
const app::Plan& computed(StageId until) {
    static std::map<StageId, app::Plan> plans;
    auto it = plans.find(until);
    if (it != plans.end()) return it->second;
    auto p = app::open_plan(crownprep::fixtures::sample_case_dir(1) / "case.json");
    EXPECT_TRUE(p) << p.error().message;
    app::PipelineOptions o;
    o.until = until;
    for (const auto& r : app::run_pipeline(*p, o))
        EXPECT_NE(r.status, app::StageStatus::Failed) << app::stage_key(r.stage) << ": " << r.message;
    return plans.emplace(until, std::move(*p)).first->second;
}

/// A window's state without the window: the plan, its scene objects and the tools.
struct Harness {
    gui::AppState state;
    gui::ToolSet tools;
    NoImages images;
    gui::ToolContext ctx{state, images};

    explicit Harness(StageId until) {
        gui::adopt_plan(state, computed(until), crownprep::fixtures::sample_case_dir(1) / "case.json");
        gui::sync_scene(state);
        // A plain projection for the handles: x, y in mm -> 100 px per mm.
        ctx.screen_of = [](const Eigen::Vector3d& p) { return glm::dvec2(100.0 * p.x(), 100.0 * p.y()); };
    }
    gui::Tool& tool(const char* key) {
        state.active_tool = key;
        return *tools.find(key);
    }
    /// What a click on `object` at scene point `p` reports.
    gui::Pick pick(const std::string& object, const Eigen::Vector3d& scene) {
        const gui::ViewObject* o = state.find(object);
        EXPECT_NE(o, nullptr) << object;
        const Eigen::Vector3d local = o ? o->to_world.inverse() * scene : scene;
        gui::Pick k;
        k.point = {scene.x(), scene.y(), scene.z()};
        k.local = {local.x(), local.y(), local.z()};
        k.object = object;
        return k;
    }
    void frame() {
        gui::drive_plan(state, tools, ctx);
        gui::sync_scene(state, state.ct_placement_override ? &*state.ct_placement_override : nullptr);
        for (const auto& t : tools.tools()) t->update(ctx);
    }
    void wait_for_jobs() {
        for (int i = 0; i < 6000 && state.jobs.any_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        frame();
    }
};

}  // namespace

TEST(MarginToolLogic, ClicksDragsAndDeletesAreUndoableStepsInTheScanFrame) {
    Harness h(StageId::Margin);
    gui::Tool& t = h.tool("margin");
    const auto before = h.state.plan.doc().picks.margin;
    ASSERT_EQ(before.size(), 8u);
    // A click on the scan near the loop inserts a pick between its neighbours.
    const Eigen::Vector3d p = 0.5 * (before[0].mm + before[1].mm);
    ASSERT_TRUE(t.click(h.ctx, h.pick(gui::kScanObject, p), 0));
    ASSERT_EQ(h.state.plan.doc().picks.margin.size(), 9u);
    EXPECT_EQ(h.state.plan.doc().picks.margin[1].mm, p) << "inserted between picks 1 and 2, scan frame";
    h.frame();
    EXPECT_FALSE(h.state.plan.stale(StageId::Margin)) << "the margin re-traces at once";
    // A click on another object is not a margin pick.
    gui::Pick other;
    other.point = {p.x(), p.y(), p.z()};
    other.object = gui::kTruthObject;
    EXPECT_FALSE(t.click(h.ctx, other, 0));
    // Drag pick 3: press on its handle, move twice, release: one step.
    const Eigen::Vector3d p3 = h.state.plan.doc().picks.margin[2].mm;
    gui::HoverEvent e;
    e.cursor = h.ctx.screen_of(p3);
    e.left_down = e.left_pressed = true;
    e.pick = h.pick(gui::kScanObject, p3);
    EXPECT_TRUE(t.hover(h.ctx, e));
    e.left_pressed = false;
    for (double dz : {0.05, 0.1}) {
        e.pick = h.pick(gui::kScanObject, p3 + Eigen::Vector3d(0, 0, dz));
        EXPECT_TRUE(t.hover(h.ctx, e));
    }
    e.left_down = false;
    EXPECT_FALSE(t.hover(h.ctx, e));
    EXPECT_EQ(h.state.plan.doc().picks.margin[2].mm, p3 + Eigen::Vector3d(0, 0, 0.1));
    // Right-click on a handle deletes it.
    e.cursor = h.ctx.screen_of(h.state.plan.doc().picks.margin[5].mm);
    e.pick.reset();
    t.hover(h.ctx, e);
    EXPECT_TRUE(t.click(h.ctx, std::nullopt, 1));
    EXPECT_EQ(h.state.plan.doc().picks.margin.size(), 8u);
    // Three steps: insert, drag, delete; undone in turn back to the case's picks.
    EXPECT_EQ(h.state.history.undo_steps(), 3u);
    EXPECT_EQ(h.state.history.undo_label(), "delete margin point 6");
    ASSERT_TRUE(gui::undo(h.state));
    EXPECT_EQ(h.state.history.undo_label(), "move margin point 3");
    ASSERT_TRUE(gui::undo(h.state));
    ASSERT_TRUE(gui::undo(h.state));
    EXPECT_EQ(h.state.plan.doc().picks.margin, before);
}

TEST(RegisterToolLogic, CtPointsAreStoredInTheCtFrameWhereverTheToothIsShown) {
    Harness h(StageId::Registration);
    gui::Tool& t = h.tool("register");
    const gui::ViewObject* ct = h.state.find(gui::kCtToothObject);
    ASSERT_NE(ct, nullptr);
    const Eigen::Isometry3d T = ct->to_world;
    EXPECT_TRUE(T.isApprox(h.state.plan.frames().ct_to_scan)) << "the CT tooth is shown through the registration";
    ASSERT_FALSE(T.isApprox(Eigen::Isometry3d::Identity()));
    const auto& pk = h.state.plan.doc().picks;
    const std::size_t n = pk.registration_ct.size();
    // A click on the CT tooth where it is shown: the stored point is the CT-frame one.
    const Eigen::Vector3d ct_point = pk.registration_ct[0].mm + Eigen::Vector3d(0.1, 0, 0);
    ASSERT_TRUE(t.click(h.ctx, h.pick(gui::kCtToothObject, T * ct_point), 0));
    ASSERT_EQ(h.state.plan.doc().picks.registration_ct.size(), n + 1);
    EXPECT_LT((h.state.plan.doc().picks.registration_ct.back().mm - ct_point).norm(), 1e-9);
    // Dragging a CT handle writes CT-frame points too (a drag once wrote scene points).
    const Eigen::Vector3d first = h.state.plan.doc().picks.registration_ct[0].mm;
    gui::HoverEvent e;
    e.cursor = h.ctx.screen_of(T * first);
    e.left_down = e.left_pressed = true;
    e.pick = h.pick(gui::kCtToothObject, T * first);
    ASSERT_TRUE(t.hover(h.ctx, e));
    e.left_pressed = false;
    const Eigen::Vector3d moved = first + Eigen::Vector3d(0, 0.2, 0);
    e.pick = h.pick(gui::kCtToothObject, T * moved);
    t.hover(h.ctx, e);
    e.left_down = false;
    t.hover(h.ctx, e);
    EXPECT_LT((h.state.plan.doc().picks.registration_ct[0].mm - moved).norm(), 1e-9);
    // A click on the scan stores the scan-frame point.
    const Eigen::Vector3d s = pk.registration_scan[1].mm;
    ASSERT_TRUE(t.click(h.ctx, h.pick(gui::kScanObject, s), 0));
    EXPECT_EQ(h.state.plan.doc().picks.registration_scan.back().mm, s);
    // Each click one step; the registration goes stale, the margin does not.
    EXPECT_EQ(h.state.history.undo_steps(), 3u);
    EXPECT_TRUE(h.state.plan.stale(StageId::Registration));
    EXPECT_FALSE(h.state.plan.stale(StageId::Margin));
}

TEST(RegisterToolLogic, TheDeviationMapIsComputedOnceNotPerFrameOrSlider) {
    Harness h(StageId::Registration);
    gui::Tool& t = h.tool("register");
    for (int i = 0; i < 5; ++i) h.frame();
    const auto computations = [&] { return t.state_json(h.ctx)["deviation_computations"].get<int>(); };
    const int after_first = computations();
    EXPECT_GE(after_first, 1);
    EXPECT_EQ(h.state.find(gui::kCtToothObject)->field.style, crownprep::render::FieldStyle::Deviation);
    ASSERT_TRUE(t.run_action(h.ctx, "deviation", {"0.5", "0.05"}));
    for (int i = 0; i < 5; ++i) h.frame();
    EXPECT_EQ(computations(), after_first) << "a colour change must not recompute the distances";
    EXPECT_FLOAT_EQ(h.state.find(gui::kCtToothObject)->field.range_mm, 0.5f);
    // Another tool takes the colours off; coming back shows the map without recomputing it.
    h.state.active_tool = "view";
    h.frame();
    EXPECT_EQ(h.state.find(gui::kCtToothObject)->field.style, crownprep::render::FieldStyle::None);
    h.state.active_tool = "register";
    h.frame();
    EXPECT_EQ(computations(), after_first);
}

TEST(AxisToolLogic, TheOriginStaysInTheScanFrameRunAfterRun) {
    Harness h(StageId::Fusion);
    gui::Tool& t = h.tool("axis");
    t.activate(h.ctx);
    const Eigen::Vector3d origin = h.state.plan.doc().picks.axis_origin->mm + Eigen::Vector3d(0.2, 0, 0);
    ASSERT_TRUE(t.click(h.ctx, h.pick(gui::kFusedObject, origin), 0));
    for (int run = 0; run < 2; ++run) {
        ASSERT_TRUE(t.run_action(h.ctx, "axis", {}));
        h.wait_for_jobs();
        ASSERT_TRUE(h.state.plan.has(StageId::Axis)) << h.state.stage_error[app::index(StageId::Axis)];
        EXPECT_EQ(h.state.plan.doc().picks.axis_origin->mm, origin) << "run " << run << " moved the pick";
        EXPECT_EQ(h.state.plan.output<app::AxisOutput>()->origin_pick.mm, origin);
    }
    // The bands show on the fused tooth while the tool is active.
    EXPECT_EQ(h.state.find(gui::kFusedObject)->field.style, crownprep::render::FieldStyle::Bands);
    // Undo takes the axis run back, then the click.
    EXPECT_EQ(h.state.history.undo_label(), "Long axis from geodesics");
}

TEST(PlanView, TheSceneIsAViewOfThePlansOutputs) {
    Harness h(StageId::ClinicalCrown);
    for (const char* name : {gui::kScanObject, gui::kCtToothObject, gui::kScanCrownObject, gui::kGingivaObject,
                             gui::kFusedObject, gui::kClinicalCrownObject, gui::kRootObject})
        EXPECT_NE(h.state.find(name), nullptr) << name;
    const std::uint64_t fused_rev = h.state.find(gui::kFusedObject)->revision;
    // An edit that stales outputs keeps showing them (the last good result) ...
    h.state.plan.edit([](app::Case& c) { c.picks.margin[0].mm.x() += 0.1; });
    gui::sync_scene(h.state);
    EXPECT_EQ(h.state.find(gui::kFusedObject)->revision, fused_rev);
    // ... and a cleared output disappears from the scene.
    h.state.plan.clear(StageId::ClinicalCrown);
    gui::sync_scene(h.state);
    EXPECT_EQ(h.state.find(gui::kClinicalCrownObject), nullptr);
    EXPECT_EQ(h.state.find(gui::kRootObject), nullptr);
    EXPECT_NE(h.state.find(gui::kFusedObject), nullptr);
}

/// Frames until the whole-plan run ends (at most two minutes); the last log line.
std::string run_whole_plan(Harness& h) {
    gui::run_whole_plan(h.state);
    for (int i = 0; i < 12000 && h.state.run_whole_plan; ++i) {
        h.frame();
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_FALSE(h.state.run_whole_plan) << "still running after two minutes";
    return h.state.log.entries().empty() ? std::string() : h.state.log.entries().back().text;
}

// One click from an opened case to the robot's result: every stale stage runs in order, each
// once what it reads is current, as `crownprep run` does.
TEST(PlanView, BringingThePlanUpToDateRunsEveryStaleStageInOrder) {
    Harness h(StageId::Fusion);
    ASSERT_TRUE(h.state.plan.stale(StageId::Ablation));
    const std::string last = run_whole_plan(h);
    for (StageId s : app::all_stages())
        EXPECT_FALSE(h.state.plan.stale(s))
            << app::stage_key(s) << ": " << h.state.stage_error[app::index(s)];
    EXPECT_NE(last.find("up to date"), std::string::npos) << last;
    ASSERT_NE(h.state.plan.output<app::AblationOutput>(), nullptr);
    EXPECT_NE(h.state.find(gui::kPreparationObject), nullptr) << "the scene follows";
}

// Without the margin picks the run stops at the margin, says so and why, and leaves the rest.
TEST(PlanView, BringingThePlanUpToDateStopsWhereAPickIsMissing) {
    Harness h(StageId::Fusion);
    h.state.plan.edit([](app::Case& c) { c.picks.margin.clear(); });
    const std::string last = run_whole_plan(h);
    EXPECT_NE(last.find("stopped at"), std::string::npos) << last;
    EXPECT_NE(last.find(app::stage_title(StageId::Margin)), std::string::npos) << last;
    EXPECT_NE(last.find("click at least 3 points"), std::string::npos) << last;
    EXPECT_TRUE(h.state.plan.stale(StageId::Margin));
    EXPECT_TRUE(h.state.plan.stale(StageId::Ablation));
    EXPECT_FALSE(h.state.plan.stale(StageId::CtTooth))
        << "what does not read the margin stays current";
}

TEST(StageRunner, TheLatestRunOfAStageWins) {
    gui::StageRunner runner;
    auto slow = [](int tag, int ms) {
        app::StageRun r;
        r.stage = StageId::Axis;
        r.input_id = static_cast<app::ContentId>(tag);
        r.work = [ms](const geo::Progress& p, geo::Report&) -> geo::Result<app::StageValue> {
            for (int i = 0; i < ms; ++i) {
                if (p.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "cancelled");
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
            return app::StageValue(std::make_shared<const app::AxisOutput>());
        };
        return r;
    };
    runner.start(slow(1, 2000), "first", false);
    runner.start(slow(2, 50), "second", false);
    EXPECT_TRUE(runner.running(StageId::Axis));
    std::vector<gui::FinishedStage> done;
    for (int i = 0; i < 400 && done.empty(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        done = runner.collect();
    }
    ASSERT_EQ(done.size(), 1u);
    EXPECT_EQ(done[0].run.input_id, 2u);
    runner.join_all();
    EXPECT_TRUE(runner.collect().empty()) << "the cancelled first run is dropped";
}

// A script waits on `any_pending`: a job that has finished but is not yet collected still holds
// the plan's next result, so the script must not read the state in between.
TEST(StageRunner, AFinishedJobIsPendingUntilCollected) {
    gui::StageRunner runner;
    app::StageRun r;
    r.stage = StageId::Axis;
    r.input_id = 7;
    r.work = [](const geo::Progress&, geo::Report&) -> geo::Result<app::StageValue> {
        return app::StageValue(std::make_shared<const app::AxisOutput>());
    };
    runner.start(std::move(r), "quick", false);
    for (int i = 0; i < 400 && runner.any_running(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_FALSE(runner.any_running()) << "the job ended";
    EXPECT_TRUE(runner.any_pending()) << "its result waits for collect";
    EXPECT_EQ(runner.collect().size(), 1u);
    EXPECT_FALSE(runner.any_pending());
}

TEST(Playback, PlaysPausesScrubsAndEnds) {
    gui::Playback p;
    EXPECT_FALSE(p.active());
    p.start("register", 1.0);
    EXPECT_TRUE(p.playing());
    p.update(0.25);
    EXPECT_EQ(p.frame(4), 1);
    p.pause();
    p.update(10);
    EXPECT_DOUBLE_EQ(p.time(), 0.25);
    p.seek(0.9);
    p.resume();
    p.set_speed(2.0);
    p.update(0.1);
    EXPECT_TRUE(p.finished());
    EXPECT_FALSE(p.playing());
    EXPECT_EQ(p.frame(10), 9);
    EXPECT_TRUE(p.owned_by("register"));
    p.stop();
    EXPECT_FALSE(p.active());
}
