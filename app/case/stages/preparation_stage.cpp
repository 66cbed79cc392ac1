// Stage 9: the parametric full-crown preparation (paper: "Parametric design of full crown
// preparation"): shoulder, convergent axial wall and reduced occlusal surface from the fused
// tooth, the margin and the long axis (geometry/prep/preparation_designer.h).

#include <cmath>
#include <mutex>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/core/parallel.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::app {

namespace {

using namespace stages;

/// The designer of the last (tooth, pulp, margin, axis): the expensive part of a design (the cut,
/// the outline frames, the occlusal height field, the pulp distance grid) is done once per
/// upstream change, and a slider only re-runs design(). The designer is not thread-safe: the
/// mutex serialises a slider's restarted runs.
struct DesignerCache {
    std::mutex mutex;
    MeshPtr tooth, pulp;  // held so the pointers stay unique while cached
    std::vector<Eigen::Vector3d> margin;
    geo::Axis axis;
    std::optional<geo::PreparationDesigner> designer;
    std::shared_ptr<const geo::TriangleBvh> original;  // for the thickness map

    bool matches(const PreparationInputs& in) const {
        return designer && tooth == in.tooth && pulp == in.pulp && margin == in.margin &&
               axis.origin == in.axis.origin && axis.direction == in.axis.direction;
    }
};

DesignerCache& designer_cache() {
    static DesignerCache cache;
    return cache;
}

/// Below this a prepared vertex counts as the untouched original (the root, the margin line).
constexpr double kUntouchedMm = 0.005;

/// The reduction thickness per vertex (closest distance to the original surface) and the
/// undercut faces: prepared faces whose normal points away from the insertion direction.
void reduction_maps(const geo::TriangleBvh& original, const geo::Axis& axis,
                    PreparationOutput& out) {
    const geo::TriMesh& m = *out.tooth;
    std::vector<Eigen::Vector3d> pts(m.n_vertices());
    for (auto v : m.vertices()) pts[static_cast<std::size_t>(v.idx())] = geo::to_eigen(m.point(v));
    out.thickness_mm.assign(pts.size(), PreparationOutput::kNoReduction);
    // Only the prepared crown's vertices need a distance: the root is the original's own surface
    // (the design lists its triangles' regions; the half-edge mesh keeps the vertex order).
    std::vector<std::uint32_t> query;
    const geo::PreparationDesign* d = out.design.get();
    if (d && d->face_regions.size() == d->mesh.triangles.size() && d->mesh.positions.size() == pts.size()) {
        std::vector<char> crown(pts.size(), 0);
        for (std::size_t f = 0; f < d->mesh.triangles.size(); ++f)
            if (d->face_regions[f] != geo::PrepRegion::Root)
                for (auto v : d->mesh.triangles[f]) crown[v] = 1;
        for (std::uint32_t i = 0; i < pts.size(); ++i)
            if (crown[i]) query.push_back(i);
    } else {
        query.resize(pts.size());
        for (std::uint32_t i = 0; i < pts.size(); ++i) query[i] = i;
    }
    geo::parallel_for(
        query.size(), 2,
        [&](std::size_t b, std::size_t e) {
            for (std::size_t q = b; q < e; ++q) {
                const std::uint32_t i = query[q];
                if (auto c = original.closest_point(pts[i]); c && c->distance > kUntouchedMm)
                    out.thickness_mm[i] = static_cast<float>(c->distance);
            }
        },
        2048);
    out.min_thickness_mm = 1e30;
    for (float t : out.thickness_mm)
        if (t < PreparationOutput::kNoReduction)
            out.min_thickness_mm = std::min<double>(out.min_thickness_mm, t);
    if (out.min_thickness_mm > 1e29) out.min_thickness_mm = 0;
    // An axial wall leaning outward by more than about 1 degree is an undercut.
    const double limit = -std::sin(1.0 * M_PI / 180.0);
    out.undercut.assign(pts.size(), 0.0f);
    for (auto f : m.faces()) {
        std::array<std::size_t, 3> idx{};
        int k = 0, prepared = 0;
        for (auto v : m.fv_range(f)) {
            idx[static_cast<std::size_t>(k++)] = static_cast<std::size_t>(v.idx());
            if (out.thickness_mm[static_cast<std::size_t>(v.idx())] <
                PreparationOutput::kNoReduction)
                ++prepared;
        }
        if (prepared < 3) continue;
        const Eigen::Vector3d n = (pts[idx[1]] - pts[idx[0]]).cross(pts[idx[2]] - pts[idx[0]]);
        const double area2 = n.norm();
        if (!(area2 > 0) || n.dot(axis.direction) / area2 >= limit) continue;
        out.undercut_area_mm2 += 0.5 * area2;
        for (std::size_t i : idx) out.undercut[i] = 1.0f;
    }
}

}  // namespace

geo::Result<PreparationOutput> run_preparation(const PreparationInputs& in,
                                               const geo::Progress& progress, geo::Report& report) {
    if (!in.tooth) return geo::make_error(geo::ErrorCode::InvalidInput, "Preparation: no tooth");
    DesignerCache& cache = designer_cache();
    std::lock_guard lock(cache.mutex);
    if (!cache.matches(in)) {
        cache.designer.reset();
        progress.report(0.05, "preparing the designer (cut, outline, occlusal field)");
        geo::PreparationInput input;
        input.tooth = in.tooth.get();
        input.pulp = in.pulp.get();
        input.margin = in.margin;
        input.axis = in.axis;
        auto designer = geo::PreparationDesigner::create(input, progress);
        if (!designer) return designer.error();
        cache.designer.emplace(std::move(*designer));
        cache.original = std::make_shared<const geo::TriangleBvh>(*in.tooth);
        cache.tooth = in.tooth;
        cache.pulp = in.pulp;
        cache.margin = in.margin;
        cache.axis = in.axis;
    }
    if (progress.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "cancelled");
    progress.report(0.8, "designing");
    auto design = cache.designer->design(preparation_params(in.parameters));
    if (!design) return design.error();
    auto tooth = geo::build_trimesh(design->mesh);
    if (!tooth) return tooth.error();
    for (const auto& w : design->report.warnings) report.warn(w);
    PreparationOutput out;
    out.design = std::make_shared<const geo::PreparationDesign>(std::move(*design));
    out.tooth = std::make_shared<const geo::TriMesh>(std::move(*tooth));
    if (in.maps) reduction_maps(*cache.original, in.axis, out);
    return out;
}

json design_json(const PreparationOutput& prep, const ParameterValues& parameters) {
    if (!prep.design && prep.saved_design_json.is_object()) return prep.saved_design_json;
    json j;
    for (ParamId id :
         {ParamId::OcclusalReductionMm, ParamId::ShoulderWidthMm, ParamId::ConvergenceDeg,
          ParamId::MarginType, ParamId::ShoulderRadiusMm, ParamId::LineAngleRadiusMm,
          ParamId::MarginHeightMm, ParamId::FissureSmoothingMm}) {
        const ParameterSpec& s = spec(id);
        if (s.kind == ParamKind::Choice)
            j[s.key] = parameters.text(id);
        else
            j[s.key] = parameters.get(id);
    }
    j["triangles"] = prep.tooth ? prep.tooth->n_faces() : 0;
    if (!prep.thickness_mm.empty()) {
        j["min_reduction_thickness_mm"] = prep.min_thickness_mm;
        j["undercut_area_mm2"] = prep.undercut_area_mm2;
    }
    if (!prep.design) return j;
    const geo::PreparationFigures& f = prep.design->figures;
    j["figures"] = {{"generators", f.generators},
                    {"inserted_generators", f.inserted_generators},
                    {"min_abutment_height_mm", f.min_abutment_height_mm},
                    {"max_abutment_height_mm", f.max_abutment_height_mm},
                    {"min_wall_height_mm", f.min_wall_height_mm},
                    {"occlusal_area_mm2", f.occlusal_area_mm2},
                    {"original_volume_mm3", f.original_volume_mm3},
                    {"prepared_volume_mm3", f.prepared_volume_mm3},
                    {"removed_volume_mm3", f.removed_volume_mm3},
                    {"smoothing_max_shift_mm", f.smoothing_max_shift_mm},
                    {"smoothing_mean_shift_mm", f.smoothing_mean_shift_mm}};
    j["axis"] = {{"origin", point_json(prep.design->axis.origin)},
                 {"direction", point_json(prep.design->axis.direction)}};
    if (const auto& p = prep.design->pulp)
        j["pulp"] = {{"min_dentine_mm", p->min_thickness_mm},
                     {"where", point_json(p->where)},
                     {"region", geo::to_string(p->region)},
                     {"place", p->place},
                     {"warning_below_mm", p->warning_threshold_mm},
                     {"vertices_below_warning", p->vertices_below_warning}};
    else
        j["pulp"] = nullptr;
    j["warnings"] = prep.design->report.warnings;
    return j;
}

namespace {

StageDeps deps(const Case&) {
    return {{StageId::Fusion, StageId::Margin, StageId::Axis}, {}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::Preparation, StageId::Fusion);
    if (!fused) return fused.error();
    auto margin = need_output<MarginOutput>(plan, StageId::Preparation, StageId::Margin);
    if (!margin) return margin.error();
    auto axis = need_output<AxisOutput>(plan, StageId::Preparation, StageId::Axis);
    if (!axis) return axis.error();
    PreparationInputs in;
    in.tooth = (*fused)->tooth;
    in.pulp = (*fused)->pulp;
    in.margin = (*margin)->loop;
    in.axis = (*axis)->axis;
    in.parameters = plan.doc().parameters;
    return StageRun{
        StageId::Preparation, plan.expected_input_id(StageId::Preparation),
        [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
            auto out = run_preparation(in, p, r);
            if (!out) return out.error();
            return StageValue(std::make_shared<const PreparationOutput>(std::move(*out)));
        }};
}

json figures(const Plan& plan) {
    auto p = plan.output<PreparationOutput>();
    if (!p) return nullptr;
    return design_json(*p, plan.doc().parameters);
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto p = plan.output<PreparationOutput>();
    if (!p) return {};
    if (auto w = write_mesh_result(dir, "preparation.stl", *p->tooth, files); !w) return w;
    if (auto w = write_json_file(dir / "design.json", design_json(*p, plan.doc().parameters)); !w)
        return w;
    files.push_back("design.json");
    return {};
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    // The design's regions and loops are not saved: the mesh is, and a slider move recomputes the
    // rest (the designer's precomputation is then redone once).
    auto tooth = read_mesh_result(dir, "preparation.stl");
    if (!tooth) return tooth.error();
    PreparationOutput out;
    out.tooth = *tooth;
    if (auto j = read_json_file(dir / "design.json")) out.saved_design_json = std::move(*j);
    return StageValue(std::make_shared<const PreparationOutput>(std::move(out)));
}

}  // namespace

const StageDef& preparation_stage() {
    static const StageDef def{
        StageId::Preparation, deps, true, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
