// Stage 6: the fused tooth (paper Fig 4): the registered CT tooth deformed onto the scan crown by
// Laplacian coordinates, so the crown is scan-accurate and the roots are the CT's. A case may
// instead give the tooth directly (inputs.tooth, scan frame), e.g. a scanned crown with no CT.

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/deform/fuse_ct_with_scan.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::app {

namespace {

geo::TriMesh transformed(const geo::TriMesh& mesh, const Eigen::Isometry3d& T) {
    geo::TriMesh m = mesh;
    for (auto v : m.vertices()) m.set_point(v, geo::to_point(T * geo::to_eigen(m.point(v))));
    m.update_normals();
    return m;
}

}  // namespace

geo::Result<FusionOutput> run_fusion(const geo::TriMesh& ct_tooth, const geo::TriMesh* ct_pulp,
                                     const Eigen::Isometry3d& ct_to_scan,
                                     const geo::TriMesh& scan_crown, const geo::Progress& progress,
                                     geo::Report& report) {
    progress.report(0.05, "placing the CT tooth in the scan frame");
    const geo::TriMesh moved = transformed(ct_tooth, ct_to_scan);
    progress.report(0.15, "fusing by Laplacian deformation");
    auto fused = geo::fuse_ct_with_scan(moved, scan_crown, {}, progress);
    if (!fused) return fused.error();
    report.merge(fused->report);
    FusionOutput out;
    out.tooth = std::make_shared<const geo::TriMesh>(std::move(fused->mesh));
    if (ct_pulp) out.pulp = std::make_shared<const geo::TriMesh>(transformed(*ct_pulp, ct_to_scan));
    out.crown_mean_distance_mm = fused->crown_mean_distance_mm;
    out.crown_max_distance_mm = fused->crown_max_distance_mm;
    out.constrained = fused->constrained;
    out.anchored = fused->anchored;
    out.flipped_faces = fused->flipped_faces;
    if (fused->flipped_faces > 0)
        report.warn("fusion folded " + std::to_string(fused->flipped_faces) +
                    " faces; check the registration");
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case& c) {
    if (!c.inputs.tooth.empty()) return {{}, {DocPart::ToothFile}};
    return {{StageId::CtTooth, StageId::Registration, StageId::ScanCrown}, {}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    const StageId self = StageId::Fusion;
    const ContentId id = plan.expected_input_id(self);
    if (const fs::path file = plan.doc().inputs.tooth; !file.empty())
        return StageRun{self, id,
                        [file](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                            p.report(0.1, "reading the tooth");
                            auto m = geo::read_mesh(file, &r);
                            if (!m) return m.error();
                            FusionOutput out;
                            out.tooth = std::make_shared<const geo::TriMesh>(std::move(*m));
                            out.from_file = true;
                            return StageValue(std::make_shared<const FusionOutput>(std::move(out)));
                        }};
    auto ct = need_output<CtToothOutput>(plan, self, StageId::CtTooth);
    if (!ct) return ct.error();
    auto reg = need_output<RegistrationOutput>(plan, self, StageId::Registration);
    if (!reg) return needs(self, "register the CT tooth to the scan first");
    auto crown = need_output<ScanCrownOutput>(plan, self, StageId::ScanCrown);
    if (!crown) return needs(self, "cut the scan crown along the margin first (Margin tool)");
    auto c = *ct;
    const Eigen::Isometry3d T = (*reg)->ct_to_scan;
    MeshPtr scan_crown = (*crown)->crown;
    return StageRun{
        self, id,
        [c, T, scan_crown](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
            auto out = run_fusion(*c->tooth, c->pulp.get(), T, *scan_crown, p, r);
            if (!out) return out.error();
            // The enamel moves rigidly with the CT tooth (the fusion only reshapes
            // the crown's outer surface to the scan, by micrometres on a good scan).
            if (c->enamel)
                out->enamel = std::make_shared<const geo::TriMesh>(transformed(*c->enamel, T));
            return StageValue(std::make_shared<const FusionOutput>(std::move(*out)));
        }};
}

json figures(const Plan& plan) {
    auto f = plan.output<FusionOutput>();
    if (!f) return nullptr;
    return {{"triangles", f->tooth->n_faces()},
            {"from_file", f->from_file},
            {"crown_mean_distance_mm", f->crown_mean_distance_mm},
            {"crown_max_distance_mm", f->crown_max_distance_mm},
            {"constrained", f->constrained},
            {"anchored", f->anchored},
            {"flipped_faces", f->flipped_faces}};
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto f = plan.output<FusionOutput>();
    if (!f) return {};
    if (auto w = write_mesh_result(dir, "fused_tooth.stl", *f->tooth, files); !w) return w;
    if (f->pulp)
        if (auto w = write_mesh_result(dir, "pulp.stl", *f->pulp, files); !w) return w;
    if (f->enamel) return write_mesh_result(dir, "enamel.stl", *f->enamel, files);
    return {};
}

geo::Result<StageValue> read(const Plan& plan, const fs::path& dir) {
    auto tooth = read_mesh_result(dir, "fused_tooth.stl");
    if (!tooth) return tooth.error();
    FusionOutput out;
    out.tooth = *tooth;
    out.from_file = !plan.doc().inputs.tooth.empty();
    std::error_code ec;
    if (fs::exists(dir / "pulp.stl", ec)) {
        auto pulp = read_mesh_result(dir, "pulp.stl");
        if (!pulp) return pulp.error();
        out.pulp = *pulp;
    }
    if (fs::exists(dir / "enamel.stl", ec)) {
        auto enamel = read_mesh_result(dir, "enamel.stl");
        if (!enamel) return enamel.error();
        out.enamel = *enamel;
    }
    return StageValue(std::make_shared<const FusionOutput>(std::move(out)));
}

}  // namespace

const StageDef& fusion_stage() {
    static const StageDef def{StageId::Fusion, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
