// Stage 12: the ablation simulated pass by pass along the laser path (geometry/laser/
// ablation_simulator.h: dexels along the beam, Gaussian tracks of the material model's depth),
// compared with the design: residual and over-ablation, with or without robot noise.

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/laser/ablation_evaluation.h"
#include "geometry/laser/ablation_simulator.h"

namespace crownprep::app {

std::optional<geo::RobotNoise> robot_noise(double noise_mm) {
    if (!(noise_mm > 0)) return std::nullopt;
    // The published robot's focus error is about twice its lateral one (0.1 vs 0.05 mm).
    geo::RobotNoise n;
    n.position_sigma_mm = noise_mm;
    n.focus_sigma_mm = 2.0 * noise_mm;
    return n;
}

geo::Result<AblationOutput> run_ablation(const AblationInputs& in, const geo::Progress& progress,
                                         geo::Report& report) {
    if (!in.original || !in.path)
        return geo::make_error(geo::ErrorCode::InvalidInput, "Ablation: no tooth or no laser path");
    geo::AblationOptions opt;
    opt.voxel_mm = in.voxel_mm;
    opt.noise = robot_noise(in.noise_mm);
    opt.threads = 2;
    opt.initial_surface = in.design != nullptr;
    auto result = geo::simulate_ablation(*in.original, *in.path, opt, in.design.get(),
                                         in.enamel.get(), &report, progress);
    if (!result) return result.error();
    auto surface = geo::build_trimesh(result->surface, &report);
    if (!surface) return surface.error();
    AblationOutput out;
    out.surface = std::make_shared<const geo::TriMesh>(std::move(*surface));
    out.report = nlohmann::json::parse(geo::ablation_report_to_json(*result));
    if (in.design) {
        // The result measured like any preparation (geo::evaluate_ablation_result).
        geo::EvaluateOptions eo;
        eo.axis = in.axis;
        eo.threads = 2;
        if (!in.design_targets.empty()) eo.design = in.design_targets;
        auto measured = geo::evaluate_ablation_result(result->initial_surface, *out.surface,
                                                      result->mesh_voxel_mm, eo, progress);
        if (measured) {
            out.report["measured"] =
                evaluation_summary(nlohmann::json::parse(geo::metrics_json(*measured)));
        } else {
            out.report["measured"] = {{"error", measured.error().message}};
            report.warn("the simulated result could not be measured as a preparation: " +
                        measured.error().message);
        }
    }
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) {
    return {{StageId::Fusion, StageId::Axis, StageId::Preparation, StageId::LaserPath}, {}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::Ablation, StageId::Fusion);
    if (!fused) return fused.error();
    auto prep = need_output<PreparationOutput>(plan, StageId::Ablation, StageId::Preparation);
    if (!prep) return prep.error();
    auto path = need_output<LaserPathOutput>(plan, StageId::Ablation, StageId::LaserPath);
    if (!path) return needs(StageId::Ablation, "no laser path yet: plan it first");
    AblationInputs in;
    in.original = (*fused)->tooth;
    in.design = (*prep)->tooth;
    in.enamel = (*fused)->enamel;
    in.path = (*path)->path;
    in.voxel_mm = param(plan, ParamId::AblationVoxelMm);
    in.noise_mm = param(plan, ParamId::RobotNoiseMm);
    if (auto axis = plan.output<AxisOutput>()) in.axis = axis->axis;
    in.design_targets = design_targets(plan);
    return StageRun{StageId::Ablation, plan.expected_input_id(StageId::Ablation),
                    [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        auto out = run_ablation(in, p, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const AblationOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto a = plan.output<AblationOutput>();
    if (!a) return nullptr;
    return a->report;
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto a = plan.output<AblationOutput>();
    if (!a) return {};
    if (auto w = write_mesh_result(dir, "ablation.stl", *a->surface, files); !w) return w;
    if (auto w = write_json_file(dir / "ablation.json", a->report); !w) return w;
    files.push_back("ablation.json");
    return {};
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto surface = read_mesh_result(dir, "ablation.stl");
    if (!surface) return surface.error();
    auto j = read_json_file(dir / "ablation.json");
    if (!j) return j.error();
    AblationOutput out;
    out.surface = *surface;
    out.report = std::move(*j);
    return StageValue(std::make_shared<const AblationOutput>(std::move(out)));
}

}  // namespace

const StageDef& ablation_stage() {
    static const StageDef def{StageId::Ablation, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
