// Stages 9-12 of the plan on the built-in sample case: the preparation designed from the plan's
// fused tooth, margin and axis, measured by the independent evaluator against the parameters, the
// laser path planned and the ablation simulated; what goes stale when a design slider moves; and
// the stage commands (`design`, `evaluate`, `laser`, `ablate`) on the results of `run`, with bad
// input.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "app/case/pipeline.h"
#include "app/case/stages.h"
#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/laser/laser_path.h"
#include "geometry/mesh_ops/components.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/spatial/bvh.h"

namespace app = crownprep::app;
namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using app::StageId;
using crownprep::clitest::run_crownprep;
using crownprep::clitest::sh_quote;

namespace {

/// The exit code of `crownprep ARGS`, printing its output when it is not `expected`.
int exit_of(const std::string& args, int expected) {
    auto r = run_crownprep(args);
    if (r.exit_code != expected) std::printf("crownprep %s\n%s\n", args.c_str(), r.out.c_str());
    return r.exit_code;
}

nlohmann::json read_json(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in, nullptr, false);
}

/// The sample case computed through the evaluation (shared per process). A coarser ablation
/// voxel keeps the simulation test quick; the figures at 20 um are the benchmark's.
app::Plan& computed_plan() {
    static app::Plan plan = [] {
        auto p = app::open_plan(crownprep::fixtures::sample_case_dir(1) / "case.json");
        EXPECT_TRUE(p) << p.error().message;
        app::PipelineOptions o;
        o.until = StageId::Evaluation;
        for (const auto& r : app::run_pipeline(*p, o))
            EXPECT_EQ(r.status, app::StageStatus::Done)
                << app::stage_key(r.stage) << ": " << r.message;
        return std::move(*p);
    }();
    return plan;
}

bool set_param(app::Plan& plan, app::ParamId id, double v) {
    bool ok = false;
    plan.edit([&](app::Case& c) { ok = static_cast<bool>(c.parameters.set(id, v)); });
    return ok;
}

/// Whether `p` lies inside (or on) the closed, outward mesh: the side of the nearest triangle.
bool inside(const geo::TriMesh& mesh, const geo::TriangleBvh& bvh, const Eigen::Vector3d& p) {
    auto c = bvh.closest_point(p);
    if (!c) return false;
    if (c->distance < 1e-4) return true;
    std::array<Eigen::Vector3d, 3> t;
    int k = 0;
    for (auto v : mesh.fv_range(mesh.face_handle(static_cast<int>(c->triangle))))
        t[k++] = geo::to_eigen(mesh.point(v));
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
    return n.dot(p - c->point) <= 0;
}

double stat(const nlohmann::json& m, const char* key, const char* part, const char* what) {
    const auto& p = part ? m.at(key).at(part) : m.at(key);
    return p.at(what).get<double>();
}

}  // namespace

TEST(PreparationStage, IsClosedInsideTheOriginalAndMeetsItsParameters) {
    app::Plan& plan = computed_plan();
    auto prep = plan.output<app::PreparationOutput>();
    auto fused = plan.output<app::FusionOutput>();
    ASSERT_TRUE(prep && fused);
    const geo::MeshInfo info = geo::analyze_mesh(*prep->tooth);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.nonmanifold_vertices, 0u);
    // Inside the original: every prepared vertex is inside or on the original surface.
    const geo::TriangleBvh original(*fused->tooth);
    std::size_t outside = 0;
    for (auto v : prep->tooth->vertices())
        if (!inside(*fused->tooth, original, geo::to_eigen(prep->tooth->point(v)))) ++outside;
    EXPECT_EQ(outside, 0u);
    // The maps the Design tool shows.
    ASSERT_EQ(prep->thickness_mm.size(), prep->tooth->n_vertices());
    EXPECT_GT(prep->min_thickness_mm, 0.2);
    EXPECT_LT(prep->undercut_area_mm2, 0.05);
    // The evaluator (an independent path) measures the design's parameters about the plan's axis.
    auto ev = plan.output<app::EvaluationOutput>();
    ASSERT_TRUE(ev);
    const auto& m = ev->metrics;
    EXPECT_NEAR(stat(m, "shoulder_width_mm", nullptr, "mean"), 1.0, 0.01);
    EXPECT_LT(stat(m, "shoulder_width_mm", "error", "max"), 0.02);
    EXPECT_NEAR(stat(m, "convergence_deg", nullptr, "mean"), 6.0, 0.2);
    EXPECT_LT(stat(m, "convergence_deg", "error", "max"), 0.5);
    // Fissure smoothing (default) moves the occlusal surface a little off the exact reduction.
    EXPECT_NEAR(stat(m, "occlusal_reduction_mm", nullptr, "mean"), 2.0, 0.05);
}

TEST(PreparationStage, ASliderStalesTheDesignAndLaterButNotTheAxis) {
    app::Plan plan = computed_plan();
    ASSERT_TRUE(plan.has(StageId::Evaluation));
    auto before = plan.output<app::PreparationOutput>();
    ASSERT_TRUE(set_param(plan, app::ParamId::ShoulderWidthMm, 0.6));
    EXPECT_FALSE(plan.stale(StageId::Axis));
    EXPECT_FALSE(plan.stale(StageId::ClinicalCrown));
    EXPECT_TRUE(plan.stale(StageId::Preparation));
    EXPECT_TRUE(plan.stale(StageId::Evaluation));
    EXPECT_TRUE(plan.stale(StageId::LaserPath));
    EXPECT_TRUE(plan.stale(StageId::Ablation));
    // The live path: the designer made for the first design is reused; the new design is narrower.
    auto run = app::stage_def(StageId::Preparation).prepare(plan);
    ASSERT_TRUE(run) << run.error().message;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(app::run_and_store(plan, std::move(*run)));
    // What a slider step costs in the window (design, half-edge mesh, maps); a figure, not a bound.
    std::printf(
        "[design] slider step (designer reused): %.0f ms\n",
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    auto after = plan.output<app::PreparationOutput>();
    ASSERT_TRUE(after && after != before);
    EXPECT_LT(after->design->figures.removed_volume_mm3,
              before->design->figures.removed_volume_mm3);
    EXPECT_FALSE(plan.stale(StageId::Preparation));
    EXPECT_TRUE(plan.stale(StageId::Evaluation));
}

TEST(PreparationStage, AnImpossibleDesignIsRefusedAndTheLastOneStays) {
    app::Plan plan = computed_plan();
    auto before = plan.output<app::PreparationOutput>();
    // A 3 mm occlusal reduction with a 1.5 mm shoulder and 20 deg, the margin 2 mm up, on a sample
    // molar: the reduced occlusal surface runs into the shoulder; a clear refusal.
    ASSERT_TRUE(set_param(plan, app::ParamId::OcclusalReductionMm, 3.0));
    ASSERT_TRUE(set_param(plan, app::ParamId::ShoulderWidthMm, 1.5));
    ASSERT_TRUE(set_param(plan, app::ParamId::ConvergenceDeg, 20.0));
    ASSERT_TRUE(set_param(plan, app::ParamId::MarginHeightMm, 2.0));
    auto run = app::stage_def(StageId::Preparation).prepare(plan);
    ASSERT_TRUE(run);
    auto ok = app::run_and_store(plan, std::move(*run));
    ASSERT_FALSE(ok)
        << "the sample molar took a 3 mm / 1.5 mm / 20 deg design with the margin 2 mm up";
    EXPECT_EQ(ok.error().code, geo::ErrorCode::InvalidInput) << ok.error().message;
    EXPECT_FALSE(ok.error().message.empty());
    EXPECT_EQ(plan.output<app::PreparationOutput>(), before);
}

TEST(PreparationStage, SampleSeed3IsDesignedAndMeetsItsParameters) {
    // Seed 3's margin (traced on the scan) lies up to 0.08 mm off the fused tooth; the cut along it
    // left a 0.26 mm spike on the root's boundary and the design was refused: "the margin outline
    // is not star-shaped about the axis (it turns back near margin point 153, at azimuth 278°)".
    auto plan = app::open_plan(crownprep::fixtures::sample_case_dir(3) / "case.json");
    ASSERT_TRUE(plan) << plan.error().message;
    app::PipelineOptions o;
    o.until = StageId::Evaluation;
    for (const auto& r : app::run_pipeline(*plan, o))
        ASSERT_EQ(r.status, app::StageStatus::Done) << app::stage_key(r.stage) << ": " << r.message;
    auto prep = plan->output<app::PreparationOutput>();
    ASSERT_TRUE(prep);
    const geo::MeshInfo info = geo::analyze_mesh(*prep->tooth);
    EXPECT_TRUE(info.closed);
    auto ev = plan->output<app::EvaluationOutput>();
    ASSERT_TRUE(ev);
    const auto& m = ev->metrics;
    std::printf(
        "[ seed 3 design ] shoulder %.4f mm (max error %.4f), convergence %.3f deg, "
        "occlusal %.4f mm\n",
        stat(m, "shoulder_width_mm", nullptr, "mean"), stat(m, "shoulder_width_mm", "error", "max"),
        stat(m, "convergence_deg", nullptr, "mean"),
        stat(m, "occlusal_reduction_mm", nullptr, "mean"));
    EXPECT_NEAR(stat(m, "shoulder_width_mm", nullptr, "mean"), 1.0, 0.01);
    EXPECT_LT(stat(m, "shoulder_width_mm", "error", "max"), 0.02);
    EXPECT_NEAR(stat(m, "convergence_deg", nullptr, "mean"), 6.0, 0.2);
    EXPECT_NEAR(stat(m, "occlusal_reduction_mm", nullptr, "mean"), 2.0, 0.05);
}

TEST(LaserStages, PathAndSimulationOnTheSampleMolar) {
    app::Plan plan = computed_plan();
    ASSERT_TRUE(set_param(plan, app::ParamId::AblationVoxelMm, 0.04));
    app::PipelineOptions o;
    for (const auto& r : app::run_pipeline(plan, o))
        ASSERT_NE(r.status, app::StageStatus::Failed)
            << app::stage_key(r.stage) << ": " << r.message;
    auto path = plan.output<app::LaserPathOutput>();
    ASSERT_TRUE(path);
    // The sample has a CBCT: the laser's enamel is the one segmented from it (the generator's
    // enamel is ~256 mm3), not the fixed thickness.
    EXPECT_TRUE(path->enamel_from_cbct);
    auto fused = plan.output<app::FusionOutput>();
    ASSERT_TRUE(fused && fused->enamel);
    const double enamel_mm3 = geo::signed_volume(*fused->enamel);
    EXPECT_GT(enamel_mm3, 180.0);
    EXPECT_LT(enamel_mm3, 330.0);
    std::printf("[ laser stage ] enamel from the CBCT %.1f mm3; job %.1f min, %d layers\n",
                enamel_mm3, path->time_s / 60.0, path->layers);
    EXPECT_GT(path->layers, 10);
    EXPECT_GT(path->volume_mm3, 10.0);
    // Minutes, not seconds or hours: the published system takes about 17 min per molar.
    EXPECT_GT(path->time_s, 60.0);
    EXPECT_LT(path->time_s, 3600.0);
    auto ab = plan.output<app::AblationOutput>();
    ASSERT_TRUE(ab);
    // The simulated surface is welded from marching cubes, its touching sheets split and its
    // detached specks left out: one closed manifold, nothing dropped.
    const geo::MeshInfo ab_info = geo::analyze_mesh(*ab->surface);
    EXPECT_EQ(ab_info.boundary_edges, 0u);
    EXPECT_EQ(ab_info.nonmanifold_vertices, 0u);
    EXPECT_EQ(ab_info.components, 1u);
    const auto& r = ab->report;
    // The result measured like any preparation (the evaluator, about the plan's axis): each
    // parameter's mean within 0.05 mm / 1 degree of the design.
    ASSERT_TRUE(r.contains("measured")) << r.dump();
    const auto& measured = r.at("measured");
    ASSERT_FALSE(measured.contains("error")) << measured.dump();
    const auto mean_of = [&](const char* key) { return measured.at(key).at("mean").get<double>(); };
    std::printf(
        "[ laser stage ] the result measured: occlusal %.3f mm, shoulder %.3f mm, "
        "convergence %.2f deg (design 2 / 1 / 6)\n",
        mean_of("occlusal_reduction_mm"), mean_of("shoulder_width_mm"), mean_of("convergence_deg"));
    EXPECT_NEAR(mean_of("occlusal_reduction_mm"),
                plan.doc().parameters.get(app::ParamId::OcclusalReductionMm), 0.05);
    EXPECT_NEAR(mean_of("shoulder_width_mm"),
                plan.doc().parameters.get(app::ParamId::ShoulderWidthMm), 0.05);
    EXPECT_NEAR(mean_of("convergence_deg"), plan.doc().parameters.get(app::ParamId::ConvergenceDeg),
                1.0);
    EXPECT_NEAR(r.at("removed_mm3").get<double>(), path->volume_mm3, 0.15 * path->volume_mm3);
    // What the design removes is nearly all gone, and almost nothing of what stays: the volumes
    // (the single-column maxima on walls are the simulator tests' business, geometry/laser).
    EXPECT_LT(r.at("residual").at("volume_mm3").get<double>(), 0.03 * path->volume_mm3);
    EXPECT_LT(r.at("over_ablation").at("volume_mm3").get<double>(), 0.005 * path->volume_mm3);
    // With the CBCT's enamel, whose surface runs along the beam under the bulge, no floating skin
    // stays there (measured 0.31 mm at most, on the shoulder; 0.51 mm under the bulge when the
    // planner counted those columns by the CBCT's tissue).
    std::printf("[ laser stage ] residual max %.3f mm, over-ablation max %.3f mm\n",
                r.at("residual").at("max_mm").get<double>(),
                r.at("over_ablation").at("max_mm").get<double>());
    EXPECT_LT(r.at("residual").at("max_mm").get<double>(), 0.45);
    EXPECT_LT(r.at("edge_residual").at("max_mm").get<double>(), 0.15);
    // Over the floors (occlusal surface, shoulder), how much misses the tolerances (one layer of
    // residual, one pass of over-cut): measured 1.5 % and 2.3 %, residual p99 0.125 mm; guarded
    // at ~1.5x. More than on geometry/laser's molar (0.4 % and 0.25 %), which has a fixed enamel
    // thickness and the fixture's prep; most of the misses here are dentine columns at the
    // wall's foot and the margin's edge.
    const auto& fl = r.at("floors");
    std::printf(
        "[ laser stage ] floors %.1f mm2: residual beyond %.2f mm on %.2f %%, cut beyond "
        "%.1f um on %.2f %%\n",
        fl.at("area_mm2").get<double>(), fl.at("residual_tolerance_mm").get<double>(),
        100 * fl.at("residual_beyond").get<double>(),
        1000 * fl.at("over_tolerance_mm").get<double>(), 100 * fl.at("over_beyond").get<double>());
    EXPECT_GT(fl.at("area_mm2").get<double>(), 20.0);
    EXPECT_LT(fl.at("residual_beyond").get<double>(), 0.025);
    EXPECT_LT(fl.at("over_beyond").get<double>(), 0.035);
    EXPECT_LT(fl.at("residual_p99_mm").get<double>(), 0.19);
}

// Scan and finish is a parameter of the path stage (laser_finish_rounds): changing it makes the
// stage stale, and the path it plans is the main job followed by the finishing jobs, one path
// along one beam with the same removal.
TEST(LaserStages, FinishingJobsAreAParameterOfThePathStage) {
    app::Plan plan = computed_plan();
    app::PipelineOptions o;
    o.until = StageId::LaserPath;
    for (const auto& r : app::run_pipeline(plan, o))
        ASSERT_NE(r.status, app::StageStatus::Failed)
            << app::stage_key(r.stage) << ": " << r.message;
    auto one = plan.output<app::LaserPathOutput>();
    ASSERT_TRUE(one);
    ASSERT_TRUE(set_param(plan, app::ParamId::LaserFinishRounds, 1));
    EXPECT_TRUE(plan.stale(StageId::LaserPath));
    for (const auto& r : app::run_pipeline(plan, o))
        ASSERT_NE(r.status, app::StageStatus::Failed)
            << app::stage_key(r.stage) << ": " << r.message;
    auto finished = plan.output<app::LaserPathOutput>();
    ASSERT_TRUE(finished);
    std::printf("[ laser stage ] one job %d layers, %.1f min; with a finishing job %d, %.1f min\n",
                one->layers, one->time_s / 60, finished->layers, finished->time_s / 60);
    EXPECT_GT(finished->layers, one->layers);
    EXPECT_GT(finished->time_s, one->time_s);
    EXPECT_LT(finished->time_s, 1.2 * one->time_s);
    EXPECT_DOUBLE_EQ(finished->volume_mm3, one->volume_mm3);
    EXPECT_EQ(finished->finishing_jobs(), 1);
    EXPECT_EQ(finished->main_layers(), one->layers);
    EXPECT_EQ(finished->path->finishing_starts, std::vector<int>{one->layers});
    EXPECT_TRUE(geo::validate_path(*finished->path));
}

TEST(PrepCommands, DesignEvaluateLaserAblateOnTheResultsOfRun) {
    const fs::path dir = crownprep::fixtures::temp_dir("prep-commands");
    const fs::path out = dir / "results";
    const fs::path c = crownprep::fixtures::sample_case_dir(1) / "case.json";
    ASSERT_EQ(0, exit_of("run " + sh_quote(c.string()) + " --out " + sh_quote(out.string()) +
                             " --until axis --quiet",
                         0));
    const std::string fused = sh_quote((out / "fused_tooth.stl").string());
    const std::string margin = sh_quote((out / "margin.json").string());
    const std::string axis = sh_quote((out / "axis.json").string());
    const fs::path prep = dir / "prep.stl";
    ASSERT_EQ(0, exit_of("design --tooth " + fused + " --margin " + margin + " --axis " + axis +
                             " --preset paper-b --out " + sh_quote(prep.string()),
                         0));
    const auto design = read_json(dir / "prep.design.json");
    ASSERT_TRUE(design.is_object());
    EXPECT_DOUBLE_EQ(design.at("shoulder_width_mm").get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(design.at("convergence_deg").get<double>(), 4.0);
    // The evaluator reads the design file and reports the errors against it.
    const fs::path metrics = dir / "metrics.json";
    ASSERT_EQ(0, exit_of("evaluate --before " + fused + " --after " + sh_quote(prep.string()) +
                             " --axis " + axis + " --design " +
                             sh_quote((dir / "prep.design.json").string()) + " --out " +
                             sh_quote(metrics.string()),
                         0));
    const auto m = read_json(metrics);
    ASSERT_TRUE(m.is_object());
    EXPECT_LT(stat(m, "shoulder_width_mm", "error", "max"), 0.02);
    EXPECT_LT(stat(m, "convergence_deg", "error", "max"), 0.5);
    EXPECT_EQ(m.at("shoulder_width_mm").at("values").size(), 6u);
    EXPECT_EQ(m.at("convergence_deg").at("values").size(), 3u);
    // A laser path and a (coarse) simulation of it.
    const fs::path path = dir / "path.json";
    ASSERT_EQ(0, exit_of("laser --before " + fused + " --after " + sh_quote(prep.string()) +
                             " --axis " + axis + " --out " + sh_quote(path.string()),
                         0));
    const auto pj = read_json(path);
    ASSERT_TRUE(pj.is_object());
    EXPECT_GT(pj.at("time_s").get<double>(), 0.0);
    EXPECT_FALSE(pj.at("layers").empty());
    // With the enamel run segmented from the CBCT (enamel.stl): the enamel thins towards the
    // cervix instead of the fixed 1.5 mm shell, so fewer slow enamel passes: a shorter job.
    const fs::path path_enamel = dir / "path_enamel.json";
    ASSERT_EQ(
        0, exit_of("laser --before " + fused + " --after " + sh_quote(prep.string()) + " --axis " +
                       axis + " --enamel " + sh_quote((out / "enamel.stl").string()) + " --out " +
                       sh_quote(path_enamel.string()),
                   0));
    const auto pe = read_json(path_enamel);
    ASSERT_TRUE(pe.is_object());
    std::printf("[ laser CLI ] job %.1f min with the CBCT's enamel, %.1f min with a fixed 1.5 mm\n",
                pe.at("time_s").get<double>() / 60.0, pj.at("time_s").get<double>() / 60.0);
    EXPECT_LT(pe.at("time_s").get<double>(), 0.98 * pj.at("time_s").get<double>());
    // Without a CBCT enamel the shell's thickness is the user's (--enamel-mm; 0: all dentine,
    // about twice as fast); the path carries it to the simulator. Out of range: nothing written.
    const fs::path path_dentine = dir / "path_dentine.json";
    ASSERT_EQ(0, exit_of("laser --before " + fused + " --after " + sh_quote(prep.string()) +
                             " --axis " + axis + " --enamel-mm 0 --out " +
                             sh_quote(path_dentine.string()),
                         0));
    const auto pdj = read_json(path_dentine);
    ASSERT_TRUE(pdj.is_object());
    EXPECT_EQ(pdj.at("parameters").at("material").at("enamel_thickness_mm").get<double>(), 0.0);
    EXPECT_LT(pdj.at("time_s").get<double>(), 0.8 * pj.at("time_s").get<double>());
    EXPECT_EQ(1, exit_of("laser --before " + fused + " --after " + sh_quote(prep.string()) +
                             " --axis " + axis + " --enamel-mm 7 --out " +
                             sh_quote((dir / "thick.json").string()),
                         1));
    EXPECT_FALSE(fs::exists(dir / "thick.json"));
    const fs::path result = dir / "ablated.stl", report = dir / "report.json";
    ASSERT_EQ(0, exit_of("ablate --tooth " + fused + " --path " + sh_quote(path.string()) +
                             " --design " + sh_quote(prep.string()) + " --voxel-mm 0.05 --out " +
                             sh_quote(result.string()) + " --report " + sh_quote(report.string()),
                         0));
    const auto rj = read_json(report);
    ASSERT_TRUE(rj.is_object());
    const double to_remove = pj.at("volume_mm3").get<double>();
    EXPECT_NEAR(rj.at("removed_mm3").get<double>(), to_remove, 0.15 * to_remove);
    EXPECT_LT(rj.at("residual").at("volume_mm3").get<double>(), 0.03 * to_remove);
    EXPECT_LT(rj.at("over_ablation").at("volume_mm3").get<double>(), 0.01 * to_remove);
    EXPECT_LT(rj.at("residual").at("max_mm").get<double>(), 0.6);

    // Bad input: out of range, unknown preset, the output on an input, a missing file, a path
    // that is not a path.
    EXPECT_EQ(1, exit_of("design --tooth " + fused + " --margin " + margin + " --axis " + axis +
                             " --shoulder 5 --out " + sh_quote((dir / "x.stl").string()),
                         1));
    EXPECT_EQ(1, exit_of("design --tooth " + fused + " --margin " + margin + " --axis " + axis +
                             " --preset nope --out " + sh_quote((dir / "x.stl").string()),
                         1));
    EXPECT_EQ(2, exit_of("design --tooth " + fused + " --margin " + margin + " --axis " + axis +
                             " --out " + fused,
                         2));
    EXPECT_EQ(
        2, exit_of("evaluate --before " + sh_quote((dir / "missing.stl").string()) + " --after " +
                       sh_quote(prep.string()) + " --out " + sh_quote((dir / "m2.json").string()),
                   2));
    EXPECT_EQ(2, exit_of("ablate --tooth " + fused + " --path " + margin + " --out " +
                             sh_quote((dir / "y.stl").string()),
                         2));
    EXPECT_FALSE(fs::exists(dir / "x.stl"));
    EXPECT_FALSE(fs::exists(dir / "y.stl"));
    EXPECT_FALSE(fs::exists(dir / "m2.json"));
}
