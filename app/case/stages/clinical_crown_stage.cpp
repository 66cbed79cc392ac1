// Stage 8: the clinical crown and root (paper: "Acquisition of clinical crown 3D data"): the fused
// tooth cut along the margin.

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/cut/cut_along_polyline.h"

namespace crownprep::app {

geo::Result<ClinicalCrownOutput> run_clinical_crown(const geo::TriMesh& tooth,
                                                    const std::vector<Eigen::Vector3d>& loop,
                                                    const Eigen::Vector3d& occlusal) {
    // The crown is the occlusal side: the part holding the tooth's highest point along the
    // occlusal direction (a closed tooth has no boundary to tell the parts apart).
    geo::CutOptions opt;
    double best = -1e300;
    for (auto v : tooth.vertices()) {
        const double h = geo::to_eigen(tooth.point(v)).dot(occlusal);
        if (h > best) {
            best = h;
            opt.crown_point = geo::to_eigen(tooth.point(v));
        }
    }
    auto cut = geo::cut_along_polyline(tooth, loop, opt);
    if (!cut) return cut.error();
    return ClinicalCrownOutput{std::make_shared<const geo::TriMesh>(std::move(cut->crown)),
                               std::make_shared<const geo::TriMesh>(std::move(cut->rest))};
}

namespace {

using namespace stages;

StageDeps deps(const Case&) { return {{StageId::Fusion, StageId::Margin}, {DocPart::Orientation}}; }

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::ClinicalCrown, StageId::Fusion);
    if (!fused) return fused.error();
    auto margin = need_output<MarginOutput>(plan, StageId::ClinicalCrown, StageId::Margin);
    if (!margin) return margin.error();
    MeshPtr tooth = (*fused)->tooth;
    auto m = *margin;
    const Eigen::Vector3d occlusal = plan.occlusal();
    return StageRun{StageId::ClinicalCrown, plan.expected_input_id(StageId::ClinicalCrown),
                    [tooth, m, occlusal](const geo::Progress& p, geo::Report&) -> geo::Result<StageValue> {
                        p.report(0.1, "cutting the tooth along the margin");
                        auto out = run_clinical_crown(*tooth, m->loop, occlusal);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const ClinicalCrownOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto c = plan.output<ClinicalCrownOutput>();
    if (!c) return nullptr;
    return {{"crown_triangles", c->crown->n_faces()}, {"root_triangles", c->root->n_faces()}};
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto c = plan.output<ClinicalCrownOutput>();
    if (!c) return {};
    if (auto w = write_mesh_result(dir, "clinical_crown.stl", *c->crown, files); !w) return w;
    return write_mesh_result(dir, "root.stl", *c->root, files);
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto crown = read_mesh_result(dir, "clinical_crown.stl");
    if (!crown) return crown.error();
    auto root = read_mesh_result(dir, "root.stl");
    if (!root) return root.error();
    return StageValue(std::make_shared<const ClinicalCrownOutput>(ClinicalCrownOutput{*crown, *root}));
}

}  // namespace

const StageDef& clinical_crown_stage() {
    static const StageDef def{StageId::ClinicalCrown, deps, true, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
