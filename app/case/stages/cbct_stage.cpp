// Stage 2: the CBCT volume (a DICOM series folder, or a NRRD / NIfTI file), in the CT frame.

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::app {

geo::Result<VolumeOutput> run_cbct(const std::filesystem::path& path, geo::Report& report) {
    auto v = geo::read_volume(path, &report);
    if (!v) return v.error();
    return VolumeOutput{std::make_shared<const geo::Volume>(std::move(*v))};
}

namespace {

using namespace stages;

StageDeps deps(const Case&) { return {{}, {DocPart::CbctFile}}; }

geo::Result<StageRun> prepare(const Plan& plan) {
    const fs::path path = plan.doc().inputs.cbct;
    if (path.empty()) return needs(StageId::Cbct, "the case names no CBCT (inputs.cbct)");
    return StageRun{StageId::Cbct, plan.expected_input_id(StageId::Cbct),
                    [path](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        p.report(0.05, "reading the CBCT");
                        auto out = run_cbct(path, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const VolumeOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto v = plan.output<VolumeOutput>();
    if (!v) return nullptr;
    const geo::Volume& vol = *v->volume;
    return {{"dims", {vol.dims[0], vol.dims[1], vol.dims[2]}},
            {"spacing_mm", point_json(vol.spacing_mm)}};
}

geo::Result<void> write(const Plan&, const fs::path&, std::vector<std::string>&) { return {}; }

geo::Result<StageValue> read(const Plan&, const fs::path&) {
    return geo::make_error(geo::ErrorCode::Unsupported, "the CBCT is an input: read it again");
}

}  // namespace

const StageDef& cbct_stage() {
    static const StageDef def{StageId::Cbct, deps, true, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
