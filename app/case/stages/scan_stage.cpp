// Stage 1: the dental model scan, its occlusal direction and the margin search on it.

#include "app/case/stage_runs.h"
#include "geometry/orient/occlusal_direction.h"
#include "app/case/stages/stage_common.h"
#include "geometry/io/mesh_io.h"
#include "geometry/margin/margin_tracer.h"

namespace crownprep::app {

geo::Result<ScanOutput> run_scan(const ScanInputs& in, const geo::Progress& progress,
                                 geo::Report& report) {
    progress.report(0.05, "reading the scan");
    auto mesh = geo::read_mesh(in.file, &report);
    if (!mesh) return mesh.error();
    ScanOutput out;
    if (in.occlusal) {
        out.occlusal = in.occlusal->normalized();
        out.occlusal_method = "case file";
    } else {
        progress.report(0.2, "estimating the occlusal direction");
        auto est = geo::estimate_occlusal_direction(*mesh);
        if (est) {
            out.occlusal = est->direction;
            out.occlusal_estimated = true;
            out.occlusal_confidence = est->confidence;
            out.occlusal_method = est->summary;
            if (est->confidence < geo::kLowOcclusalConfidence)
                report.warn("occlusal direction is a guess (" + est->summary +
                            "): check it in the View tool and flip it if the teeth point down");
        } else {
            out.occlusal_estimated = true;
            out.occlusal_confidence = 0.0;
            out.occlusal_method = "default +z (" + est.error().message + ")";
            report.warn("no occlusal direction found (" + est.error().message +
                        "); +z assumed: set it in the View tool");
        }
    }
    if (in.build_tracer) {
        progress.report(0.6, "curvature for the margin search");
        auto tracer = geo::MarginTracer::create(*mesh);
        if (!tracer) return tracer.error();
        out.tracer = std::make_shared<geo::MarginTracer>(std::move(*tracer));
    }
    out.mesh = std::make_shared<geo::TriMesh>(std::move(*mesh));
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) { return {{}, {DocPart::ScanFile, DocPart::Orientation}}; }

geo::Result<StageRun> prepare(const Plan& plan) {
    ScanInputs in{plan.doc().inputs.scan, plan.doc().orientation.occlusal, true};
    if (in.file.empty()) return needs(StageId::Scan, "the case names no scan (inputs.scan)");
    return StageRun{StageId::Scan, plan.expected_input_id(StageId::Scan),
                    [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
                        auto out = run_scan(in, p, r);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const ScanOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto s = plan.output<ScanOutput>();
    if (!s) return nullptr;
    return {{"triangles", s->mesh->n_faces()},
            {"vertices", s->mesh->n_vertices()},
            {"occlusal", point_json(s->occlusal)},
            {"occlusal_estimated", s->occlusal_estimated},
            {"occlusal_confidence", s->occlusal_confidence},
            {"occlusal_method", s->occlusal_method}};
}

geo::Result<void> write(const Plan&, const fs::path&, std::vector<std::string>&) { return {}; }

geo::Result<StageValue> read(const Plan&, const fs::path&) {
    return geo::make_error(geo::ErrorCode::Unsupported, "the scan is an input: read it again");
}

}  // namespace

const StageDef& scan_stage() {
    static const StageDef def{StageId::Scan, deps, true, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
