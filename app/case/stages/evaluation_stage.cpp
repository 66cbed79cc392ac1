// Stage 10: the preparation measured the paper's way (paper: "Parameter evaluation of full crown
// preparation"), by the independent evaluator (geometry/evaluate): it reads the two meshes and
// finds the shoulder, the sections and the occlusal samples itself. In the plan it measures about
// the plan's long axis, the axis the design was asked about; `crownprep evaluate` without --axis
// finds the axis from the inner margin as the paper does.

#include <cmath>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/evaluate/preparation_evaluator.h"

namespace crownprep::app {

geo::Result<EvaluationOutput> run_evaluation(const EvaluationInputs& in,
                                             const geo::Progress& progress, geo::Report& report) {
    if (!in.original || !in.prepared)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Evaluation: no original or prepared tooth");
    geo::EvaluateOptions opt;
    opt.axis = in.axis;
    opt.threads = 2;
    if (!in.design_targets.empty()) opt.design = in.design_targets;
    progress.report(0.05, "measuring the preparation");
    auto ev = geo::evaluate_preparation(*in.original, *in.prepared, opt, in.pulp.get(), progress);
    if (!ev) return ev.error();
    report.merge(ev->report);
    EvaluationOutput out;
    out.metrics = nlohmann::json::parse(geo::metrics_json(*ev));
    out.evaluation = std::make_shared<const geo::Evaluation>(std::move(*ev));
    return out;
}

nlohmann::json evaluation_summary(const nlohmann::json& metrics) {
    // The summary of each parameter; the per-sample values and sections stay in evaluation.json.
    nlohmann::json j = nlohmann::json::object();
    for (const char* key : {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"}) {
        if (!metrics.contains(key)) continue;
        nlohmann::json p = metrics[key];
        p.erase("values");
        j[key] = p;
    }
    return j;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) {
    return {{StageId::Fusion, StageId::Preparation, StageId::Axis}, {}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto fused = need_output<FusionOutput>(plan, StageId::Evaluation, StageId::Fusion);
    if (!fused) return fused.error();
    auto prep = need_output<PreparationOutput>(plan, StageId::Evaluation, StageId::Preparation);
    if (!prep) return needs(StageId::Evaluation, "no preparation yet: design it first");
    auto axis = need_output<AxisOutput>(plan, StageId::Evaluation, StageId::Axis);
    if (!axis) return axis.error();
    EvaluationInputs in;
    in.original = (*fused)->tooth;
    in.pulp = (*fused)->pulp;
    in.prepared = (*prep)->tooth;
    in.axis = (*axis)->axis;
    in.design_targets = design_targets(plan);
    return StageRun{
        StageId::Evaluation, plan.expected_input_id(StageId::Evaluation),
        [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
            auto out = run_evaluation(in, p, r);
            if (!out) return out.error();
            return StageValue(std::make_shared<const EvaluationOutput>(std::move(*out)));
        }};
}

json figures(const Plan& plan) {
    auto e = plan.output<EvaluationOutput>();
    if (!e) return nullptr;
    return evaluation_summary(e->metrics);
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto e = plan.output<EvaluationOutput>();
    if (!e) return {};
    if (auto w = write_json_file(dir / "evaluation.json", e->metrics); !w) return w;
    files.push_back("evaluation.json");
    return {};
}

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto j = read_json_file(dir / "evaluation.json");
    if (!j) return j.error();
    if (!j->is_object() || !j->contains("shoulder_width_mm"))
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "evaluation.json: not an evaluation (no shoulder_width_mm)");
    EvaluationOutput out;
    out.metrics = std::move(*j);
    return StageValue(std::make_shared<const EvaluationOutput>(std::move(out)));
}

}  // namespace

const StageDef& evaluation_stage() {
    static const StageDef def{
        StageId::Evaluation, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
