// Stage 4a: the gingival margin, traced through the margin picks on the scan by the heuristic
// search (paper eq. 1). Quick (milliseconds): the window runs it on its UI thread while a pick
// is dragged.

#include <algorithm>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/margin/propose_margin.h"
#include "geometry/measure/polyline_distance.h"

namespace crownprep::app {

geo::Result<MarginOutput> run_margin(geo::MarginTracer& tracer, const std::vector<ScanPoint>& picks) {
    if (picks.size() < 3)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Margin: " + std::to_string(picks.size()) +
                                   " pick(s); click at least 3 points along the gingival margin");
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : picks) pts.push_back(p.mm);
    auto line = tracer.trace_closed(pts);
    if (!line) return line.error();
    return MarginOutput{std::move(line->points), line->length_mm};
}

geo::Result<std::vector<ScanPoint>> propose_margin_picks(const ScanOutput& scan,
                                                         const Eigen::Vector3d& hint) {
    if (!scan.tracer)
        return geo::make_error(geo::ErrorCode::InvalidInput, "Margin: the scan has no margin search");
    auto proposed = geo::propose_margin(*scan.tracer, geo::to_arrays(*scan.mesh), hint);
    if (!proposed) return proposed.error();
    // The proposal is a traced loop already; a dozen of its points, traced again, give the same
    // smoothing and spacing as picks would, and handles the user can drag.
    std::vector<ScanPoint> picks;
    const std::size_t step = std::max<std::size_t>(1, proposed->size() / 12);
    for (std::size_t i = 0; i < proposed->size(); i += step) picks.push_back(ScanPoint{(*proposed)[i]});
    return picks;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) { return {{StageId::Scan}, {DocPart::MarginPicks}}; }

geo::Result<StageRun> prepare(const Plan& plan) {
    auto scan = need_output<ScanOutput>(plan, StageId::Margin, StageId::Scan);
    if (!scan) return scan.error();
    if (!(*scan)->tracer) return needs(StageId::Margin, "the scan has no margin search");
    const auto& picks = plan.doc().picks.margin;
    if (picks.size() < 3)
        return needs(StageId::Margin,
                     "click at least 3 points along the gingival margin (or propose one)");
    auto tracer = (*scan)->tracer;
    return StageRun{StageId::Margin, plan.expected_input_id(StageId::Margin),
                    [tracer, picks](const geo::Progress&, geo::Report&) -> geo::Result<StageValue> {
                        auto out = run_margin(*tracer, picks);
                        if (!out) return out.error();
                        return StageValue(std::make_shared<const MarginOutput>(std::move(*out)));
                    }};
}

json figures(const Plan& plan) {
    auto m = plan.output<MarginOutput>();
    if (!m) return nullptr;
    json j = {{"points", m->loop.size()}, {"length_mm", m->length_mm}};
    if (const auto& t = plan.truth(); t && !t->margin.empty()) {
        const geo::PolylineDeviation d = geo::deviation_from_closed_polyline(m->loop, t->margin);
        j["vs_truth_mean_mm"] = d.mean_mm;
        j["vs_truth_max_mm"] = d.max_mm;
    }
    return j;
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto m = plan.output<MarginOutput>();
    if (!m) return {};
    if (auto w = write_json_file(dir / "margin.json",
                                 {{"points", points_json(m->loop)}, {"length_mm", m->length_mm}});
        !w)
        return w;
    files.push_back("margin.json");
    return {};
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto pts = read_margin_file(dir / "margin.json");
    if (!pts) return pts.error();
    double length = 0;  // closed loop
    for (std::size_t i = 0; i < pts->size(); ++i) length += ((*pts)[(i + 1) % pts->size()] - (*pts)[i]).norm();
    MarginOutput out{std::move(*pts), length};
    return StageValue(std::make_shared<const MarginOutput>(std::move(out)));
}

}  // namespace

const StageDef& margin_stage() {
    static const StageDef def{StageId::Margin, deps, true, true, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
