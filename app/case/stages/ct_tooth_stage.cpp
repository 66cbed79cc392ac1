// Stage 3: the CT tooth, segmented from the CBCT at a seed (or read from inputs.ct_mesh), with
// its pulp cavity kept as a separate closed mesh for the preparation's pulp safety check.

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_ops/components.h"
#include "geometry/volume/enamel.h"
#include "geometry/volume/segmentation.h"

namespace crownprep::app {

geo::Result<CtToothOutput> run_ct_tooth(const CtToothInputs& in, const geo::Progress& progress,
                                        geo::Report& report) {
    CtToothOutput out;
    if (!in.mesh_file.empty()) {
        progress.report(0.1, "reading the CT tooth mesh");
        auto m = geo::read_mesh(in.mesh_file, &report);
        if (!m) return m.error();
        out.tooth = std::make_shared<const geo::TriMesh>(std::move(*m));
        out.from_file = true;
        return out;
    }
    if (!in.volume)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "CT tooth: no CBCT volume and no CT mesh to read");
    const ParameterValues& pv = in.parameters;
    geo::SegmentationOptions opt;
    opt.iso_hu = pv.get(ParamId::IsoHu);
    opt.smooth_iterations = pv.get_int(ParamId::CtSmoothIterations);
    // Keep the cavity: the outer shell is the tooth (its inside is solid tooth, pulp included),
    // the inner shells are the pulp the preparation must stay clear of.
    opt.fill_pulp = false;
    Eigen::Vector3d seed;
    if (in.seed) {
        seed = in.seed->mm;
    } else {
        geo::AutoSeedOptions so;
        so.connectivity = opt.connectivity;
        so.enamel_hu = pv.get(ParamId::EnamelHu);
        auto s = geo::automatic_tooth_seed(*in.volume, opt.iso_hu, so, progress);
        if (!s) return s.error();
        seed = s->position_mm;
        out.seed_automatic = true;
        out.seed_from = s->from_enamel ? "enamel" : "iso";
        if (!s->from_enamel)
            report.warn(
                "no enamel in the CBCT: seeded in the largest bright component, which "
                "may be bone; click on the tooth in a slice to place the seed");
    }
    out.seed = CtPoint{seed};
    auto mesh = geo::segment_tooth(*in.volume, seed, opt, progress, &report);
    if (!mesh) return mesh.error();
    std::vector<geo::TriMesh> parts = geo::split_components(*mesh);
    if (parts.empty())
        return geo::make_error(geo::ErrorCode::SolverFailed, "CT tooth: the segmentation is empty");
    out.tooth = std::make_shared<const geo::TriMesh>(std::move(parts.front()));
    // Inner shells face into the cavity (negative volume): flipped, they are the pulp's surface.
    geo::MeshArrays pulp;
    for (std::size_t i = 1; i < parts.size(); ++i) {
        const geo::TriMesh shell =
            geo::signed_volume(parts[i]) < 0 ? geo::flipped(parts[i]) : parts[i];
        const geo::MeshArrays a = geo::to_arrays(shell);
        const auto base = static_cast<std::uint32_t>(pulp.positions.size());
        pulp.positions.insert(pulp.positions.end(), a.positions.begin(), a.positions.end());
        for (auto t : a.triangles)
            pulp.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    }
    if (!pulp.triangles.empty())
        if (auto p = geo::build_trimesh(pulp)) out.pulp = std::make_shared<const geo::TriMesh>(*p);
    // The enamel, for the laser's depth per pass. Without it the laser assumes a fixed thickness,
    // so its absence is a warning, not a failure.
    geo::EnamelOptions eo;
    eo.enamel_hu = pv.get(ParamId::EnamelHu);
    if (auto e = geo::segment_enamel(*in.volume, *out.tooth, eo, progress))
        out.enamel = std::make_shared<const geo::TriMesh>(std::move(*e));
    else if (e.error().code == geo::ErrorCode::Cancelled)
        return e.error();
    else
        report.warn("no enamel found in the CBCT (" + e.error().message +
                    "); the laser path assumes a fixed enamel thickness");
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case& c) {
    if (!c.inputs.ct_mesh.empty()) return {{}, {DocPart::CtMeshFile}};
    return {{StageId::Cbct}, {DocPart::SegmentationSeed}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    CtToothInputs in;
    in.mesh_file = plan.doc().inputs.ct_mesh;
    in.seed = plan.doc().picks.segmentation_seed;
    in.parameters = plan.doc().parameters;
    if (in.mesh_file.empty()) {
        auto v = plan.output<VolumeOutput>();
        if (!v)
            return needs(StageId::CtTooth, plan.doc().inputs.cbct.empty()
                                               ? "the case has neither a CBCT nor a CT mesh"
                                               : "the CBCT is not loaded yet");
        in.volume = v->volume;
    }
    return StageRun{StageId::CtTooth, plan.expected_input_id(StageId::CtTooth),
                    [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        auto out = run_ct_tooth(in, p, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const CtToothOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto t = plan.output<CtToothOutput>();
    if (!t) return nullptr;
    return {{"triangles", t->tooth->n_faces()},
            {"volume_mm3", geo::signed_volume(*t->tooth)},
            {"pulp_volume_mm3", t->pulp ? geo::signed_volume(*t->pulp) : 0.0},
            {"enamel_volume_mm3", t->enamel ? geo::signed_volume(*t->enamel) : 0.0},
            {"seed_mm", point_json(t->seed.mm)},
            {"seed_automatic", t->seed_automatic},
            {"seed_from", t->seed_from},
            {"from_file", t->from_file}};
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto t = plan.output<CtToothOutput>();
    if (!t) return {};
    if (auto w = write_mesh_result(dir, "ct_tooth.stl", *t->tooth, files); !w) return w;
    if (t->pulp)
        if (auto w = write_mesh_result(dir, "ct_pulp.stl", *t->pulp, files); !w) return w;
    if (t->enamel) return write_mesh_result(dir, "ct_enamel.stl", *t->enamel, files);
    return {};
}

geo::Result<StageValue> read(const Plan& plan, const fs::path& dir) {
    auto tooth = read_mesh_result(dir, "ct_tooth.stl");
    if (!tooth) return tooth.error();
    CtToothOutput out;
    out.tooth = *tooth;
    std::error_code ec;
    if (fs::exists(dir / "ct_pulp.stl", ec)) {
        auto pulp = read_mesh_result(dir, "ct_pulp.stl");
        if (!pulp) return pulp.error();
        out.pulp = *pulp;
    }
    if (fs::exists(dir / "ct_enamel.stl", ec)) {
        auto enamel = read_mesh_result(dir, "ct_enamel.stl");
        if (!enamel) return enamel.error();
        out.enamel = *enamel;
    }
    out.from_file = !plan.doc().inputs.ct_mesh.empty();
    if (plan.doc().picks.segmentation_seed) out.seed = *plan.doc().picks.segmentation_seed;
    return StageValue(std::make_shared<const CtToothOutput>(std::move(out)));
}

}  // namespace

const StageDef& ct_tooth_stage() {
    static const StageDef def{StageId::CtTooth, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
