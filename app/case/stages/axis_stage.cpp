// Stage 7: the tooth's long axis (paper Fig 5): geodesic distance from an origin on the crown,
// stratified into layers, a line fitted through the layer centres.

#include <algorithm>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/axis/long_axis.h"
#include "geometry/axis/long_axis_iterative.h"
#include "geometry/geodesic/heat_geodesics.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::app {

namespace {

/// Where a ray down the occlusal direction through the tooth's centroid first meets the crown:
/// the central fossa region, the origin a clinician would click.
std::optional<Eigen::Vector3d> default_origin(const geo::TriMesh& tooth,
                                              const Eigen::Vector3d& occlusal) {
    const geo::BoundingBox b = geo::bounding_box(tooth);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (auto v : tooth.vertices()) c += geo::to_eigen(tooth.point(v));
    c /= static_cast<double>(std::max<std::size_t>(tooth.n_vertices(), 1));
    const geo::TriangleBvh bvh(tooth);
    const double far = 2.0 * b.size().norm() + 1.0;
    auto hit = bvh.intersect(c + far * occlusal, -occlusal);
    if (!hit) return std::nullopt;
    return hit->point;
}

}  // namespace

geo::Result<AxisOutput> run_axis(const AxisInputs& in, const geo::Progress& progress,
                                 geo::Report& report) {
    if (!in.tooth) return geo::make_error(geo::ErrorCode::InvalidInput, "Long axis: no tooth");
    AxisOutput out;
    out.layers = in.layers;
    Eigen::Vector3d origin;
    if (in.origin) {
        origin = in.origin->mm;
    } else {
        auto o = default_origin(*in.tooth, in.occlusal.normalized());
        if (!o)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   "Long axis: no origin picked and none found on the crown; "
                                   "click the central fossa");
        origin = *o;
    }
    out.origin_pick = ScanPoint{origin};
    progress.report(0.05, "factorising the heat operator");
    geo::IterativeAxisOptions opt;
    opt.axis.layers = in.layers;
    auto solver = geo::IterativeLongAxis::create(*in.tooth, opt);
    if (!solver) return solver.error();
    if (progress.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "cancelled");
    // The origin moves to where the axis through the crown's centre leaves the crown until it
    // settles, so any pick on the occlusal half gives the same axis
    // (geometry/axis/long_axis_iterative.h).
    progress.report(0.4, "geodesic layers, origin settling");
    auto axis = solver->solve(origin);
    if (!axis) return axis.error();
    out.axis = geo::Axis{axis->axis.origin, axis->axis.direction};
    if (out.axis.direction.dot(in.occlusal) < 0) out.axis.direction = -out.axis.direction;
    out.origin_used = ScanPoint{axis->origin};
    out.layer_centres = axis->axis.layer_centres;
    out.rms_mm = axis->axis.rms_mm;
    out.iterations = axis->iterations + 1;
    if (!axis->converged)
        report.warn("the axis origin did not settle after " +
                    std::to_string(axis->iterations + 1) +
                    " fits (or the axis does not leave the surface occlusally: an open mesh); "
                    "the last fit is used");
    origin = axis->origin;
    const geo::HeatGeodesics* heat = &solver->heat();  // the factorisation the solve used
    auto distance = heat->distance_from_point(origin);
    if (!distance) return distance.error();
    const double dmax = distance->maxCoeff();
    out.layer_field.resize(static_cast<std::size_t>(distance->size()));
    for (Eigen::Index i = 0; i < distance->size(); ++i)
        out.layer_field[static_cast<std::size_t>(i)] =
            dmax > 0 ? static_cast<float>((*distance)[i] / dmax) : 0.0f;
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) {
    return {{StageId::Fusion}, {DocPart::AxisOrigin, DocPart::Orientation}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::Axis, StageId::Fusion);
    if (!fused)
        return needs(StageId::Axis, "no fused tooth yet: fuse the CT tooth with the scan first");
    AxisInputs in;
    in.tooth = (*fused)->tooth;
    in.origin = plan.doc().picks.axis_origin;
    in.occlusal = plan.occlusal();
    in.layers = plan.doc().parameters.get_int(ParamId::AxisLayers);
    return StageRun{StageId::Axis, plan.expected_input_id(StageId::Axis),
                    [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        auto out = run_axis(in, p, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const AxisOutput>(std::move(*out)));
                    }};
}

json axis_json(const AxisOutput& a) {
    return {{"origin", point_json(a.axis.origin)},
            {"direction", point_json(a.axis.direction)},
            {"origin_pick", point_json(a.origin_pick.mm)},
            {"origin_used", point_json(a.origin_used.mm)},
            {"layers", a.layers},
            {"iterations", a.iterations},
            {"fit_rms_mm", a.rms_mm},
            {"layer_centres", points_json(a.layer_centres)}};
}

json figures(const Plan& plan) {
    auto a = plan.output<AxisOutput>();
    if (!a) return nullptr;
    json j = axis_json(*a);
    j.erase("layer_centres");
    if (const auto& t = plan.truth())
        j["vs_truth_deg"] =
            std::acos(std::clamp(a->axis.direction.dot(t->axis_direction), -1.0, 1.0)) * 180.0 /
            M_PI;
    return j;
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto a = plan.output<AxisOutput>();
    if (!a) return {};
    if (auto w = write_json_file(dir / "axis.json", axis_json(*a)); !w) return w;
    files.push_back("axis.json");
    return {};
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto axis = read_axis_file(dir / "axis.json");
    if (!axis) return axis.error();
    auto j = read_json_file(dir / "axis.json");
    if (!j) return j.error();
    AxisOutput out;
    out.axis = *axis;
    if (auto p = point_from_json(j->value("origin_pick", json()), "origin_pick"))
        out.origin_pick = ScanPoint{*p};
    if (auto p = point_from_json(j->value("origin_used", json()), "origin_used"))
        out.origin_used = ScanPoint{*p};
    out.layers = j->value("layers", 10);
    out.iterations = j->value("iterations", 1);
    out.rms_mm = j->value("fit_rms_mm", 0.0);
    if (auto c = points_from_json(j->value("layer_centres", json::array()), "layer_centres"))
        out.layer_centres = *c;
    return StageValue(std::make_shared<const AxisOutput>(std::move(out)));
}

}  // namespace

const StageDef& axis_stage() {
    static const StageDef def{StageId::Axis, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
