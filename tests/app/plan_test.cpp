// The plan core on the built-in sample case: what goes stale when an input changes, undo of every
// kind of edit, saving and reopening, a save killed half-way, and `crownprep run` against the
// stage commands.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <csignal>
#include <fstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "app/case/history.h"
#include "app/case/pipeline.h"
#include "app/case/stages.h"
#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"

namespace app = crownprep::app;
namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using crownprep::fixtures::read_bytes;
using app::StageId;
using crownprep::clitest::run_crownprep;
using crownprep::clitest::sh_quote;

namespace {

/// A plan of the sample case with every stage up to `until` computed (shared per process: the
/// pipeline takes ~8 s).
const app::Plan& computed_plan() {
    static const app::Plan plan = [] {
        auto p = app::open_plan(crownprep::fixtures::sample_case_dir(1) / "case.json");
        EXPECT_TRUE(p) << p.error().message;
        app::PipelineOptions o;
        o.until = StageId::Preparation;
        for (const auto& r : app::run_pipeline(*p, o))
            EXPECT_NE(r.status, app::StageStatus::Failed) << app::stage_key(r.stage) << ": " << r.message;
        return std::move(*p);
    }();
    return plan;
}

std::vector<StageId> stale_stages(const app::Plan& plan) {
    std::vector<StageId> out;
    for (StageId s : app::all_stages())
        if (plan.has(s) && plan.stale(s)) out.push_back(s);
    return out;
}

}  // namespace

TEST(PlanStaleness, EveryComputedStageIsCurrentAfterARun) {
    const app::Plan& plan = computed_plan();
    for (StageId s : {StageId::Scan, StageId::Cbct, StageId::CtTooth, StageId::Margin, StageId::ScanCrown,
                      StageId::Registration, StageId::Fusion, StageId::Axis, StageId::ClinicalCrown,
                      StageId::Preparation}) {
        EXPECT_TRUE(plan.has(s)) << app::stage_key(s);
        EXPECT_FALSE(plan.stale(s)) << app::stage_key(s);
    }
}

TEST(PlanStaleness, RecuttingTheMarginStalesTheAxisAndLaterButNotTheRegistration) {
    app::Plan plan = computed_plan();
    // Move one margin pick by 0.2 mm along the scan: a re-cut.
    plan.edit([](app::Case& c) { c.picks.margin[2].mm += Eigen::Vector3d(0.2, 0, 0); });
    const std::vector<StageId> expected = {StageId::Margin, StageId::ScanCrown, StageId::Fusion,
                                           StageId::Axis, StageId::ClinicalCrown, StageId::Preparation};
    EXPECT_EQ(stale_stages(plan), expected);
    EXPECT_FALSE(plan.stale(StageId::Registration));
    EXPECT_FALSE(plan.stale(StageId::CtTooth));
    // Running the plan again brings everything back; only the stale stages ran.
    app::PipelineOptions o;
    o.until = StageId::Preparation;
    for (const auto& r : app::run_pipeline(plan, o)) {
        const bool was_stale = std::find(expected.begin(), expected.end(), r.stage) != expected.end();
        EXPECT_EQ(r.status, was_stale ? app::StageStatus::Done : app::StageStatus::Current) << app::stage_key(r.stage);
    }
    EXPECT_TRUE(stale_stages(plan).empty());
}

TEST(PlanStaleness, AParameterStalesItsStageAndWhatFollows) {
    app::Plan plan = computed_plan();
    const int layers = plan.doc().parameters.get_int(app::ParamId::AxisLayers);
    plan.edit([&](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::AxisLayers, layers + 2)); });
    EXPECT_EQ(stale_stages(plan), (std::vector<StageId>{StageId::Axis, StageId::Preparation}));
    plan.edit([&](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::AxisLayers, layers)); });
    EXPECT_TRUE(stale_stages(plan).empty()) << "the same inputs again: current again";
    plan.edit([](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::IsoHu, 1100)); });
    for (StageId s : {StageId::CtTooth, StageId::Registration, StageId::Fusion, StageId::Axis, StageId::ClinicalCrown,
                      StageId::Preparation})
        EXPECT_TRUE(plan.stale(s)) << app::stage_key(s);
    EXPECT_FALSE(plan.stale(StageId::ScanCrown));
    // A design slider stales the design only (and what would follow it), never the axis.
    plan.edit([](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::IsoHu, 1000)); });
    plan.edit([](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::ConvergenceDeg, 8)); });
    EXPECT_EQ(stale_stages(plan), std::vector<StageId>{StageId::Preparation});
}

TEST(PlanStaleness, ARegisteredCtPickStalesTheRegistrationOnly) {
    app::Plan plan = computed_plan();
    plan.edit([](app::Case& c) { c.picks.registration_ct[0].mm.x() += 0.1; });
    for (StageId s : {StageId::Registration, StageId::Fusion, StageId::Axis, StageId::ClinicalCrown,
                      StageId::Preparation})
        EXPECT_TRUE(plan.stale(s)) << app::stage_key(s);
    for (StageId s : {StageId::Margin, StageId::ScanCrown, StageId::CtTooth}) EXPECT_FALSE(plan.stale(s)) << app::stage_key(s);
}

TEST(EditHistory, UndoOfEachKindOfEditReturnsTheExactEarlierState) {
    app::Plan plan = computed_plan();
    app::EditHistory history;
    const app::PlanSnapshot start = plan.snapshot();
    auto edit = [&](const std::string& label, const std::function<void(app::Case&)>& f) {
        const auto before = plan.snapshot();
        plan.edit(f);
        history.record(label, before, plan.snapshot());
    };
    // Picks added, moved, deleted.
    edit("add margin point", [](app::Case& c) { c.picks.margin.push_back(c.picks.margin.front()); });
    edit("move margin point 1", [](app::Case& c) { c.picks.margin[0].mm.z() += 0.05; });
    edit("delete margin point 2", [](app::Case& c) { c.picks.margin.erase(c.picks.margin.begin() + 1); });
    edit("add CT point", [](app::Case& c) { c.picks.registration_ct.push_back(app::CtPoint{}); });
    edit("set the axis origin", [](app::Case& c) { c.picks.axis_origin.reset(); });
    // A slider drag: many changes, one step.
    history.begin("set shoulder_width_mm", plan);
    for (double w : {0.9, 0.8, 0.7, 0.6}) plan.edit([&](app::Case& c) { ASSERT_TRUE(c.parameters.set(app::ParamId::ShoulderWidthMm, w)); });
    history.commit(plan);
    // A cut and a registration: stage results as steps (shared outputs, no copies).
    {
        const auto before = plan.snapshot();
        auto run = app::stage_def(StageId::Margin).prepare(plan);
        ASSERT_TRUE(run) << run.error().message;
        ASSERT_TRUE(app::run_and_store(plan, std::move(*run)));
        auto cut = app::stage_def(StageId::ScanCrown).prepare(plan);
        ASSERT_TRUE(cut) << cut.error().message;
        ASSERT_TRUE(app::run_and_store(plan, std::move(*cut)));
        history.record("cut", before, plan.snapshot());
    }
    EXPECT_EQ(history.undo_steps(), 7u);
    std::vector<app::PlanSnapshot> states;
    while (history.can_undo()) {
        states.push_back(plan.snapshot());
        ASSERT_TRUE(history.undo(plan));
    }
    EXPECT_TRUE(plan.doc().same_document(start.doc));
    for (StageId s : app::all_stages()) EXPECT_EQ(plan.slot(s).revision, start.slots[app::index(s)].revision) << app::stage_key(s);
    // Redo walks forward through the same states.
    for (auto it = states.rbegin(); it != states.rend(); ++it) {
        ASSERT_TRUE(history.redo(plan));
        EXPECT_TRUE(plan.doc().same_document(it->doc));
        for (StageId s : app::all_stages()) EXPECT_EQ(plan.slot(s).revision, it->slots[app::index(s)].revision);
    }
    EXPECT_DOUBLE_EQ(plan.doc().parameters.get(app::ParamId::ShoulderWidthMm), 0.6);
    ASSERT_TRUE(history.undo(plan));
    EXPECT_EQ(history.redo_label(), "cut");
}

/// The computed sample plan moved to `dir`, a copy of its case folder (the computed plan points at
/// the fixture's files; the copy is the same content elsewhere), every stage output stored.
static app::Plan computed_plan_in_copy(const fs::path& dir) {
    app::Plan plan = computed_plan();
    auto doc = app::load_case(dir / "case.json");
    EXPECT_TRUE(doc) << doc.error().message;
    app::Plan copy(doc ? *doc : app::Case{});
    for (StageId s : app::all_stages())
        if (plan.has(s)) copy.store(s, plan.slot(s).value, plan.slot(s).input_id, plan.slot(s).seconds);
    return copy;
}

TEST(PlanPersistence, SavedReopenedAndReplayedGiveIdenticalResults) {
    const fs::path dir = crownprep::fixtures::copy_of_sample_case("plan_save");
    app::Plan copy = computed_plan_in_copy(dir);
    for (StageId s : app::all_stages()) {
        if (copy.has(s)) {
            EXPECT_FALSE(copy.stale(s)) << app::stage_key(s) << ": content ids survive moving the case folder";
        }
    }
    ASSERT_TRUE(app::save_plan(copy, dir / "case.json"));

    // Reopened: every saved result is current again once the inputs are read again.
    std::vector<std::string> warnings;
    auto reopened = app::open_plan(dir / "case.json", &warnings);
    ASSERT_TRUE(reopened) << reopened.error().message;
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    app::PipelineOptions o;
    o.until = StageId::Preparation;
    for (const auto& r : app::run_pipeline(*reopened, o)) {
        const bool input = r.stage == StageId::Scan || r.stage == StageId::Cbct;
        EXPECT_EQ(r.status, input ? app::StageStatus::Done : app::StageStatus::Current) << app::stage_key(r.stage);
    }
    // Saved again unchanged: the same bytes.
    const fs::path out = dir / "out";
    const std::vector<std::string> files = {"ct_tooth.stl", "margin.json", "scan_crown.stl", "gingiva.stl",
                                            "ct_to_scan.json", "fused_tooth.stl", "axis.json",
                                            "clinical_crown.stl", "root.stl", "preparation.stl", "design.json"};
    std::map<std::string, std::string> first;
    for (const auto& f : files) first[f] = read_bytes(out / f);
    ASSERT_TRUE(app::save_plan(*reopened, dir / "case.json"));
    for (const auto& f : files) EXPECT_TRUE(read_bytes(out / f) == first[f]) << f << " changed on a plain re-save";

    // Replayed from scratch by `crownprep run`: the same results.
    const fs::path replay = crownprep::fixtures::temp_dir("plan_replay") / "results";
    auto r = run_crownprep("run " + sh_quote((dir / "case.json").string()) + " --out " + sh_quote(replay.string()) +
                           " --force --quiet --until preparation");
    ASSERT_EQ(r.exit_code, 0) << r.out;
    for (const auto& f : files) EXPECT_TRUE(read_bytes(replay / f) == first[f]) << f << " differs when replayed";
}

TEST(PlanPersistence, ASaveKilledHalfWayLeavesTheOldCaseIntact) {
    const fs::path dir = crownprep::fixtures::copy_of_sample_case("plan_kill");
    auto doc = app::load_case(dir / "case.json");
    ASSERT_TRUE(doc);
    app::Plan plan(*doc);
    const app::Plan& computed = computed_plan();
    for (StageId s : app::all_stages())
        if (computed.has(s)) plan.store(s, computed.slot(s).value, computed.slot(s).input_id);
    ASSERT_TRUE(app::save_plan(plan, dir / "case.json"));
    const std::string old_case = read_bytes(dir / "case.json");
    plan.edit([](app::Case& c) { c.name = "renamed while saving"; });
    // Kill saves of the changed plan at different moments; the case must always read, as the old
    // one or the new one, and its results must always reopen.
    for (int delay_ms : {2, 8, 20, 45, 90}) {
        const pid_t child = ::fork();
        ASSERT_GE(child, 0);
        if (child == 0) {
            for (;;) (void)app::save_plan(plan, dir / "case.json");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        ::kill(child, SIGKILL);
        int status = 0;
        ::waitpid(child, &status, 0);
        auto c = app::load_case(dir / "case.json");
        ASSERT_TRUE(c) << "after a kill at " << delay_ms << " ms: " << c.error().message;
        EXPECT_TRUE(c->name == doc->name || c->name == "renamed while saving") << c->name;
        std::vector<std::string> warnings;
        auto p = app::open_plan(dir / "case.json", &warnings);
        ASSERT_TRUE(p);
        EXPECT_TRUE(p->has(StageId::Fusion)) << "the results folder was lost at " << delay_ms << " ms";
    }
    EXPECT_FALSE(old_case.empty());
}

TEST(PlanPersistence, RunRefusesToWriteIntoAFolderOfOtherFiles) {
    const fs::path dir = crownprep::fixtures::temp_dir("plan_refuse");
    std::ofstream(dir / "notes.txt") << "mine";
    auto r = run_crownprep("run " + sh_quote((crownprep::fixtures::sample_case_dir(1) / "case.json").string()) +
                           " --out " + sh_quote(dir.string()) + " --until margin --quiet");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("folder of other files"), std::string::npos) << r.out;
    EXPECT_EQ(read_bytes(dir / "notes.txt"), "mine");
    auto same = run_crownprep("run " + sh_quote((crownprep::fixtures::sample_case_dir(1) / "case.json").string()) +
                              " --out " + sh_quote(crownprep::fixtures::sample_case_dir(1).string()) + " --quiet");
    EXPECT_EQ(same.exit_code, 2) << same.out;
}

TEST(PlanRun, ThreeSeedsGiveTheStageCommandsFiguresAndTheirTimes) {
    for (int seed : {1, 2, 3}) {
        const fs::path sample = crownprep::fixtures::sample_case_dir(seed);
        const fs::path out = crownprep::fixtures::temp_dir("plan_run_" + std::to_string(seed)) / "results";
        auto r = run_crownprep("run " + sh_quote((sample / "case.json").string()) + " --out " + sh_quote(out.string()) +
                               " --until clinical_crown --quiet");
        ASSERT_EQ(r.exit_code, 0) << r.out;
        std::ifstream in(out / "run.json");
        const nlohmann::json run = nlohmann::json::parse(in);
        std::printf("[run] seed %d:", seed);
        for (const char* key : {"ct_tooth", "margin", "scan_crown", "registration", "fusion", "axis", "clinical_crown"}) {
            const auto& e = run["stages"][key];
            ASSERT_EQ(e["status"], "done") << key << ": " << e.dump();
            std::printf(" %s %.2f s;", key, e["seconds"].get<double>());
        }
        const auto& fig = run["stages"];
        std::printf("\n[run] seed %d: registration %.4f deg / %.4f mm, fused crown mean %.4f mm, margin %.4f mm, axis %.2f deg\n",
                    seed, fig["registration"]["figures"]["vs_truth_deg"].get<double>(),
                    fig["registration"]["figures"]["vs_truth_at_tooth_mm"].get<double>(),
                    fig["fusion"]["figures"]["crown_mean_distance_mm"].get<double>(),
                    fig["margin"]["figures"]["vs_truth_mean_mm"].get<double>(),
                    fig["axis"]["figures"]["vs_truth_deg"].get<double>());
        // The stage commands on the run's own intermediate files give the same figures.
        // The exact (float64) copy of the CT tooth: the STL's float32 corners would start ICP a
        // rounding away.
        auto reg = run_crownprep("register --moving " + sh_quote((out / "exact" / "ct_tooth.ply").string()) + " --fixed " +
                                 sh_quote((sample / "scan.stl").string()) + " --moving-points " +
                                 sh_quote([&] {
                                     auto c = app::load_case(sample / "case.json");
                                     std::string s;
                                     char buf[96];
                                     for (const auto& p : c->picks.registration_ct) {
                                         std::snprintf(buf, sizeof buf, "%s%.17g,%.17g,%.17g", s.empty() ? "" : ";", p.mm.x(), p.mm.y(), p.mm.z());
                                         s += buf;
                                     }
                                     return s;
                                 }()) +
                                 " --fixed-points " + sh_quote([&] {
                                     auto c = app::load_case(sample / "case.json");
                                     std::string s;
                                     char buf[96];
                                     for (const auto& p : c->picks.registration_scan) {
                                         std::snprintf(buf, sizeof buf, "%s%.17g,%.17g,%.17g", s.empty() ? "" : ";", p.mm.x(), p.mm.y(), p.mm.z());
                                         s += buf;
                                     }
                                     return s;
                                 }()) + " --out " + sh_quote((out.parent_path() / "T.json").string()),
                                 /*with_stderr=*/false);
        ASSERT_EQ(reg.exit_code, 0) << reg.out;
        std::ifstream tin(out.parent_path() / "T.json"), rin(out / "ct_to_scan.json");
        const nlohmann::json t = nlohmann::json::parse(tin), rt = nlohmann::json::parse(rin);
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 4; ++k)
                EXPECT_NEAR(t["matrix"][i][k].get<double>(), rt["matrix"][i][k].get<double>(), k == 3 ? 1e-3 : 1e-5)
                    << "seed " << seed << ": the register command and run disagree";
        auto axis = run_crownprep("axis --mesh " + sh_quote((out / "fused_tooth.stl").string()) + " --origin " +
                                      sh_quote([&] {
                                          auto c = app::load_case(sample / "case.json");
                                          char buf[96];
                                          std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", c->picks.axis_origin->mm.x(),
                                                        c->picks.axis_origin->mm.y(), c->picks.axis_origin->mm.z());
                                          return std::string(buf);
                                      }()) +
                                      " --out " + sh_quote((out.parent_path() / "axis.json").string()),
                                  false);
        ASSERT_EQ(axis.exit_code, 0) << axis.out;
        std::ifstream ain(out.parent_path() / "axis.json"), rain(out / "axis.json");
        const nlohmann::json a = nlohmann::json::parse(ain), ra = nlohmann::json::parse(rain);
        Eigen::Vector3d d1(a["direction"][0], a["direction"][1], a["direction"][2]),
            d2(ra["direction"][0], ra["direction"][1], ra["direction"][2]);
        EXPECT_LT(std::acos(std::min(1.0, d1.dot(d2))) * 180 / M_PI, 0.01) << "seed " << seed;
    }
}

// Found by review of the fuzz harnesses: a saved ct_to_scan.json with a field of the wrong type
// threw out of open_plan (nlohmann's value()); it is a warning and the registration is redone.
TEST(PlanPersistence, ADamagedResultFileIsAWarningNotACrash) {
    const fs::path dir = crownprep::fixtures::copy_of_sample_case("plan_damaged");
    ASSERT_TRUE(app::save_plan(computed_plan_in_copy(dir), dir / "case.json"));
    const fs::path file = dir / "out" / "ct_to_scan.json";
    ASSERT_TRUE(fs::exists(file));
    std::ifstream in(file);
    nlohmann::json j = nlohmann::json::parse(in);
    in.close();
    j["rms_mm"] = "not a number";
    std::ofstream(file) << j.dump();
    std::vector<std::string> warnings;
    auto reopened = app::open_plan(dir / "case.json", &warnings);
    ASSERT_TRUE(reopened) << reopened.error().message;
    EXPECT_FALSE(reopened->has(StageId::Registration));
    bool named = false;
    for (const auto& w : warnings) named = named || w.find("ct_to_scan.json") != std::string::npos;
    EXPECT_TRUE(named) << (warnings.empty() ? std::string("no warning") : warnings.front());
}
