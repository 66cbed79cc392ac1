// Stage 11: the laser path (geometry/laser/plan_laser_path.h): the removal volume (inside the
// original, outside the preparation) peeled in focal layers along one beam direction within a
// cone about the long axis, each layer a clearance contour and an interlaced hatch, with the
// job's time estimate.

#include <algorithm>
#include <cmath>
#include <optional>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/io/atomic_file.h"
#include "geometry/laser/path_json.h"
#include "geometry/laser/plan_laser_path.h"

namespace crownprep::app {

geo::LaserParameters laser_parameters(const ParameterValues& v) {
    geo::LaserParameters l;
    l.spot_diameter_mm = v.get(ParamId::LaserSpotUm) / 1000.0;
    l.overlap = v.get(ParamId::LaserOverlap);
    l.scan_speed_mm_s = v.get(ParamId::LaserSpeedMmS);
    l.repetition_rate_khz = v.get(ParamId::LaserRateKhz);
    l.layer_step_mm = v.get(ParamId::LaserLayerMm);
    return l;
}

int LaserPathOutput::finishing_jobs() const {
    return path ? static_cast<int>(path->finishing_starts.size()) : 0;
}

int LaserPathOutput::main_layers() const {
    return path && !path->finishing_starts.empty() ? path->finishing_starts.front() : layers;
}

namespace {

using namespace stages;

/// The main job's junction guard when finishing jobs follow (LaserPlanOptions): two columns
/// each side (measured on the pipeline's CBCT case, docs/laser-accuracy.md).
constexpr int kFinishedJobJunctionGuard = 2;

/// The planner of the last (original, prepared, axis): its column model of the tooth is the
/// expensive part; the laser sliders only re-run plan(), which is const and thread-safe.
struct PlannerKey {
    MeshPtr original, prepared, enamel;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), direction = Eigen::Vector3d::Zero();
    double enamel_mm = 0.0;  ///< the fixed enamel shell's thickness (unused with an enamel mesh)
    int junction_guard_cells = 0;
    bool operator==(const PlannerKey&) const = default;
};
LastPrecomputed<PlannerKey, geo::LaserPlanner> planner_cache;

/// The stage output of a path (its totals; the tilt from the planner when known).
LaserPathOutput laser_output(geo::LaserPath path, double tilt_deg) {
    LaserPathOutput out;
    out.time_s = path.totals.time_s;
    out.length_mm = path.totals.length_mm;
    out.volume_mm3 = path.volume_mm3;
    out.pulses = path.totals.pulses;
    out.layers = static_cast<int>(path.layers.size());
    out.tilt_deg = tilt_deg;
    out.unreachable_mm3 = path.unreachable_mm3;
    out.path = std::make_shared<const geo::LaserPath>(std::move(path));
    return out;
}

}  // namespace

geo::Result<LaserPathOutput> run_laser_path(const LaserPathInputs& in,
                                            const geo::Progress& progress, geo::Report& report) {
    if (!in.original || !in.prepared)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Laser path: no original or prepared tooth");
    const double enamel_mm = in.enamel ? 0.0 : in.parameters.get(ParamId::LaserEnamelMm);
    const int finish_rounds = static_cast<int>(in.parameters.get(ParamId::LaserFinishRounds));
    // With finishing jobs the main job guards the junction (it leaves enamel there rather than
    // pit the design; the finishing jobs take it off from the scan).
    geo::LaserPlanOptions opt;
    opt.threads = 2;
    if (!in.enamel) opt.material.enamel_thickness_mm = enamel_mm;
    opt.junction_guard_cells = finish_rounds > 0 ? kFinishedJobJunctionGuard : 0;
    const auto model_tooth = [&] {
        progress.report(0.05, "modelling the tooth along the beam");
        return geo::LaserPlanner::create(*in.original, *in.prepared, in.axis, opt, in.enamel.get(),
                                         &report, progress);
    };
    auto cached =
        planner_cache.get(PlannerKey{in.original, in.prepared, in.enamel, in.axis.origin,
                                     in.axis.direction, enamel_mm, opt.junction_guard_cells},
                          model_tooth);
    if (!cached) return cached.error();
    const std::shared_ptr<const geo::LaserPlanner> planner = *cached;
    progress.report(0.6, "laying out the layers");
    auto path = planner->plan(laser_parameters(in.parameters), &report,
                              finish_rounds > 0 ? geo::Progress{{}, progress.cancel} : progress);
    if (!path) return path.error();
    if (finish_rounds > 0) {
        geo::FinishingOptions fin;
        fin.rounds = finish_rounds;
        fin.threads = opt.threads;
        const geo::Progress rounds{
            [&](double f, std::string_view phase) { progress.report(0.7 + 0.3 * f, phase); },
            progress.cancel};
        auto added = geo::append_finishing_jobs(*path, *in.original, *in.prepared, in.axis, opt,
                                                fin, in.enamel.get(), rounds);
        if (!added) return added.error();
    }
    LaserPathOutput out = laser_output(std::move(*path), planner->tilt_rad() * 180.0 / M_PI);
    out.enamel_from_cbct = in.enamel != nullptr;
    return out;
}

namespace {

StageDeps deps(const Case&) {
    return {{StageId::Fusion, StageId::Preparation, StageId::Axis}, {}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::LaserPath, StageId::Fusion);
    if (!fused) return fused.error();
    auto prep = need_output<PreparationOutput>(plan, StageId::LaserPath, StageId::Preparation);
    if (!prep) return needs(StageId::LaserPath, "no preparation yet: design it first");
    auto axis = need_output<AxisOutput>(plan, StageId::LaserPath, StageId::Axis);
    if (!axis) return axis.error();
    LaserPathInputs in;
    in.original = (*fused)->tooth;
    in.prepared = (*prep)->tooth;
    in.enamel = (*fused)->enamel;
    in.axis = (*axis)->axis;
    in.parameters = plan.doc().parameters;
    return StageRun{StageId::LaserPath, plan.expected_input_id(StageId::LaserPath),
                    [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        auto out = run_laser_path(in, p, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const LaserPathOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto l = plan.output<LaserPathOutput>();
    if (!l) return nullptr;
    return {{"time_s", l->time_s},
            {"time_min", l->time_s / 60.0},
            {"length_mm", l->length_mm},
            {"volume_mm3", l->volume_mm3},
            {"pulses", l->pulses},
            {"layers", l->layers},
            {"beam_tilt_deg", l->tilt_deg},
            {"unreachable_mm3", l->unreachable_mm3},
            {"enamel", l->enamel_from_cbct ? "cbct" : "fixed thickness"},
            {"finishing_jobs", l->finishing_jobs()},
            {"main_layers", l->main_layers()}};
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto l = plan.output<LaserPathOutput>();
    if (!l) return {};
    // Compact, as `crownprep laser` writes it: a molar's path is millions of points.
    if (auto w = geo::write_text_atomically(dir / "laser_path.json", geo::path_to_json(*l->path));
        !w)
        return w;
    files.push_back("laser_path.json");
    return {};
}

geo::Result<StageValue> read(const Plan& plan, const fs::path& dir) {
    auto path = geo::read_path_file(dir / "laser_path.json");
    if (!path) return path.error();
    // The beam's tilt is not in PATH.json: the angle between the beam and the plan's axis.
    double tilt_deg = 0;
    if (auto axis = plan.output<AxisOutput>())
        tilt_deg = std::acos(std::clamp(-path->direction.normalized().dot(axis->axis.direction),
                                        -1.0, 1.0)) *
                   180.0 / M_PI;
    LaserPathOutput out = laser_output(std::move(*path), tilt_deg);
    if (auto fused = plan.output<FusionOutput>()) out.enamel_from_cbct = fused->enamel != nullptr;
    return StageValue(std::make_shared<const LaserPathOutput>(std::move(out)));
}

}  // namespace

const StageDef& laser_path_stage() {
    static const StageDef def{
        StageId::LaserPath, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
