// Stage 12: the ablation simulated pass by pass along the laser path (geometry/laser/
// ablation_simulator.h: dexels along the beam, Gaussian tracks of the material model's depth),
// compared with the design: residual and over-ablation, with or without robot noise.

#include <cmath>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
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
        // The result measured like any preparation. Its "before" is the tooth on the
        // simulator's own lattice: against the original mesh, the dexel surface's half-voxel
        // steps would read as cut root and blur the margin.
        geo::Report quiet;
        auto before = geo::build_trimesh(result->initial_surface, &quiet);
        EvaluationInputs ev;
        ev.original = before ? std::make_shared<const geo::TriMesh>(std::move(*before)) : nullptr;
        ev.prepared = out.surface;
        ev.axis = in.axis;
        ev.design_occlusal_mm = in.design_occlusal_mm;
        ev.design_shoulder_mm = in.design_shoulder_mm;
        ev.design_convergence_deg = in.design_convergence_deg;
        // A wall on the result's lattice is a staircase of the mesh pitch (a 3° taper steps one
        // pitch sideways every 0.8 mm): positional noise of pitch / sqrt(12), so the wall fits
        // run over the steps instead of stopping at the first.
        ev.surface_noise_mm = result->mesh_voxel_mm / std::sqrt(12.0);
        geo::Report ev_report;
        auto measured = ev.original ? run_evaluation(ev, progress, ev_report)
                                    : geo::Result<EvaluationOutput>(before.error());
        if (measured) {
            out.report["measured"] = evaluation_summary(measured->metrics);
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
    in.design_occlusal_mm = param(plan, ParamId::OcclusalReductionMm);
    in.design_shoulder_mm = param(plan, ParamId::ShoulderWidthMm);
    in.design_convergence_deg = param(plan, ParamId::ConvergenceDeg);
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
