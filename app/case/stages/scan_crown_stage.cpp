// Stage 4b: the scan cut along the margin into the scan crown and the gingiva (paper Fig 2).

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/cut/cut_along_polyline.h"

namespace crownprep::app {

geo::Result<ScanCrownOutput> run_scan_crown(const geo::TriMesh& scan,
                                            const std::vector<Eigen::Vector3d>& loop) {
    // The scan is open at its base: the crown is the part that does not touch that boundary.
    auto cut = geo::cut_along_polyline(scan, loop);
    if (!cut) return cut.error();
    return ScanCrownOutput{std::make_shared<const geo::TriMesh>(std::move(cut->crown)),
                           std::make_shared<const geo::TriMesh>(std::move(cut->rest))};
}

namespace {

using namespace stages;

StageDeps deps(const Case&) { return {{StageId::Scan, StageId::Margin}, {}}; }

geo::Result<StageRun> prepare(const Plan& plan) {
    auto scan = need_output<ScanOutput>(plan, StageId::ScanCrown, StageId::Scan);
    if (!scan) return scan.error();
    auto margin = need_output<MarginOutput>(plan, StageId::ScanCrown, StageId::Margin);
    if (!margin) return margin.error();
    MeshPtr mesh = (*scan)->mesh;
    auto m = *margin;
    return StageRun{StageId::ScanCrown, plan.expected_input_id(StageId::ScanCrown),
                    [mesh, m](const geo::Progress& p, geo::Report&) -> geo::Result<StageValue> {
                        p.report(0.1, "cutting the scan along the margin");
                        auto out = run_scan_crown(*mesh, m->loop);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const ScanCrownOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto c = plan.output<ScanCrownOutput>();
    if (!c) return nullptr;
    return {{"crown_triangles", c->crown->n_faces()}, {"gingiva_triangles", c->gingiva->n_faces()}};
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto c = plan.output<ScanCrownOutput>();
    if (!c) return {};
    if (auto w = write_mesh_result(dir, "scan_crown.stl", *c->crown, files); !w) return w;
    return write_mesh_result(dir, "gingiva.stl", *c->gingiva, files);
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto crown = read_mesh_result(dir, "scan_crown.stl");
    if (!crown) return crown.error();
    auto gingiva = read_mesh_result(dir, "gingiva.stl");
    if (!gingiva) return gingiva.error();
    return StageValue(std::make_shared<const ScanCrownOutput>(ScanCrownOutput{*crown, *gingiva}));
}

}  // namespace

const StageDef& scan_crown_stage() {
    static const StageDef def{StageId::ScanCrown, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
