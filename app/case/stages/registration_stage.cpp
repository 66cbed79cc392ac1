// Stage 5: the CT -> scan rigid transform (paper: four picked point pairs, then ICP; here the
// tolerant landmarks and crop-shrinking ICP of geometry/registration/register_ct_to_scan.h, or the
// automatic search without picks). It reads the whole scan, not the scan crown, so re-cutting the
// margin leaves it current.

#include <cmath>
#include <cstdio>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"

#include "geometry/registration/register_ct_to_scan.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::app {

namespace {

// Picks farther than this from their mesh are refused: a point in the air means another frame,
// other units or a typo, and the landmark fit would still "work".
constexpr double kMaxPickDistanceMm = 2.0;

geo::Result<void> check_on_surface(const std::vector<Eigen::Vector3d>& picks,
                                   const geo::TriMesh& mesh, const char* what) {
    const geo::TriangleBvh bvh(mesh);
    for (std::size_t i = 0; i < picks.size(); ++i) {
        const auto cp = bvh.closest_point(picks[i]);
        if (!cp || cp->distance > kMaxPickDistanceMm) {
            char text[256];
            std::snprintf(
                text, sizeof text,
                "Registration: %s point %zu (%.3f, %.3f, %.3f) is %.2f mm from the surface "
                "of its mesh (at most %.0f mm); pick points on that mesh, in its frame",
                what, i + 1, picks[i].x(), picks[i].y(), picks[i].z(), cp ? cp->distance : 0.0,
                kMaxPickDistanceMm);
            return geo::make_error(geo::ErrorCode::InvalidInput, text);
        }
    }
    return {};
}

/// The registrar of the last (CT tooth, scan): its BVH, normals and kd-tree are built once, so a
/// re-pick or an automatic retry only registers. The registrar's queries are const.
stages::LastPrecomputed<std::pair<MeshPtr, MeshPtr>, geo::CtToScanRegistrar> registrar_cache;

}  // namespace

geo::Result<RegistrationOutput> run_registration(const RegistrationInputs& in,
                                                 const geo::Progress& progress,
                                                 geo::Report& report) {
    if (!in.ct_tooth || !in.scan)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Registration: needs the CT tooth and the scan");
    if (in.ct_points.size() != in.scan_points.size())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Registration: " + std::to_string(in.ct_points.size()) +
                                   " CT points but " + std::to_string(in.scan_points.size()) +
                                   " scan points: every point needs its partner");
    std::vector<Eigen::Vector3d> ct, scan;
    for (const auto& p : in.ct_points) ct.push_back(p.mm);
    for (const auto& p : in.scan_points) scan.push_back(p.mm);
    if (!ct.empty()) {
        if (auto ok = check_on_surface(ct, *in.ct_tooth, "CT"); !ok) return ok.error();
        if (auto ok = check_on_surface(scan, *in.scan, "scan"); !ok) return ok.error();
    }
    progress.report(0.02, "preparing the CT tooth and the scan");
    auto registrar = registrar_cache.get({in.ct_tooth, in.scan}, [&] {
        return geo::CtToScanRegistrar::create(*in.ct_tooth, *in.scan);
    });
    if (!registrar) return registrar.error();
    geo::CtScanRefineOptions opt;
    opt.record_history = in.record_history;
    opt.threads = 2;
    auto r = ct.empty() ? (*registrar)->automatic({}, opt, progress)
                        : (*registrar)->from_picks(ct, scan, opt, progress);
    if (!r) return r.error();
    RegistrationOutput out;
    out.ct_to_scan = r->ct_to_scan;
    out.rms_mm = r->rms_mm;
    out.overlap = r->overlap;
    out.iterations = r->iterations;
    out.converged = r->converged;
    out.normal_offset_mm = r->normal_offset_mm;
    out.automatic = ct.empty();
    out.score = r->score;
    out.confident = !out.automatic || r->search.confident;
    out.landmark_rms_mm = r->landmarks.rms_mm;
    out.landmark_residuals_mm = r->landmarks.residuals_mm;
    out.history = std::move(r->history);
    if (out.history.empty() || !out.history.back().isApprox(out.ct_to_scan))
        out.history.push_back(out.ct_to_scan);
    for (const auto& w : r->warnings) report.warn(w);
    if (out.score < geo::kLowRegistrationScore)
        report.warn("registration score " + std::to_string(out.score).substr(0, 4) +
                    " is low: check the deviation map, or pick (more) point pairs");
    return out;
}

namespace {

using namespace stages;

StageDeps deps(const Case&) {
    return {{StageId::CtTooth, StageId::Scan}, {DocPart::RegistrationPicks}};
}

geo::Result<StageRun> prepare(const Plan& plan) {
    auto ct = need_output<CtToothOutput>(plan, StageId::Registration, StageId::CtTooth);
    if (!ct) return ct.error();
    auto scan = need_output<ScanOutput>(plan, StageId::Registration, StageId::Scan);
    if (!scan) return scan.error();
    RegistrationInputs in;
    in.ct_tooth = (*ct)->tooth;
    in.scan = (*scan)->mesh;
    in.ct_points = plan.doc().picks.registration_ct;
    in.scan_points = plan.doc().picks.registration_scan;
    if (in.ct_points.size() != in.scan_points.size())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "Registration: " + std::to_string(in.ct_points.size()) +
                                   " CT points but " + std::to_string(in.scan_points.size()) +
                                   " scan points: every point needs its partner");
    if (!in.ct_points.empty() && in.ct_points.size() < 3)
        return needs(StageId::Registration,
                     "pick at least 3 matching points on the CT tooth and on the scan (or none: "
                     "automatic alignment)");
    return StageRun{
        StageId::Registration, plan.expected_input_id(StageId::Registration),
        [in](const geo::Progress& p, geo::Report& r) -> geo::Result<StageValue> {
            auto out = run_registration(in, p, r);
            if (!out) return out.error();
            return StageValue(std::make_shared<const RegistrationOutput>(std::move(*out)));
        }};
}

json transform_json(const RegistrationOutput& r) {
    return {{"matrix", matrix_json(r.ct_to_scan.matrix())},
            {"rms_mm", r.rms_mm},
            {"iterations", r.iterations},
            {"overlap", r.overlap},
            {"converged", r.converged},
            {"normal_offset_mm", r.normal_offset_mm},
            {"automatic", r.automatic},
            {"score", r.score},
            {"confident", r.confident},
            {"landmark_rms_mm", r.landmark_rms_mm},
            {"landmark_residuals_mm", r.landmark_residuals_mm}};
}

json figures(const Plan& plan) {
    auto r = plan.output<RegistrationOutput>();
    if (!r) return nullptr;
    json j = transform_json(*r);
    j.erase("matrix");
    if (const auto& t = plan.truth()) {
        const Eigen::Isometry3d e = t->ct_to_scan.inverse() * r->ct_to_scan;
        j["vs_truth_deg"] = Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI;
        // Displacement where it matters: at the tooth (the true axis origin, the CEJ centre).
        const Eigen::Vector3d c = t->axis_origin;
        j["vs_truth_at_tooth_mm"] = (r->ct_to_scan * (t->ct_to_scan.inverse() * c) - c).norm();
    }
    return j;
}

geo::Result<void> write(const Plan& plan, const fs::path& dir, std::vector<std::string>& files) {
    auto r = plan.output<RegistrationOutput>();
    if (!r) return {};
    if (auto w = write_json_file(dir / "ct_to_scan.json", transform_json(*r)); !w) return w;
    files.push_back("ct_to_scan.json");
    return {};
}

geo::Result<StageValue> read_registration(const json& j);

geo::Result<StageValue> read(const Plan&, const fs::path& dir) {
    auto j = read_json_file(dir / "ct_to_scan.json");
    if (!j) return j.error();
    if (!j->is_object())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               (dir / "ct_to_scan.json").string() + ": not a JSON object");
    // A field of the wrong type (a hand-edited or damaged results folder) makes value() throw.
    try {
        return read_registration(*j);
    } catch (const json::exception& e) {
        return geo::make_error(
            geo::ErrorCode::InvalidInput,
            (dir / "ct_to_scan.json").string() + ": a field has the wrong type (" + e.what() + ")");
    }
}

geo::Result<StageValue> read_registration(const json& jj) {
    const json* j = &jj;
    auto T = isometry_from_json(j->value("matrix", json()), "ct_to_scan.json: matrix");
    if (!T) return T.error();
    RegistrationOutput out;
    out.ct_to_scan = *T;
    out.rms_mm = j->value("rms_mm", 0.0);
    out.iterations = j->value("iterations", 0);
    out.overlap = j->value("overlap", 0.0);
    out.converged = j->value("converged", false);
    out.normal_offset_mm = j->value("normal_offset_mm", 0.0);
    out.automatic = j->value("automatic", false);
    out.score = j->value("score", 1.0);
    out.confident = j->value("confident", true);
    out.landmark_rms_mm = j->value("landmark_rms_mm", 0.0);
    if (j->contains("landmark_residuals_mm") && j->at("landmark_residuals_mm").is_array())
        for (const auto& v : j->at("landmark_residuals_mm"))
            if (v.is_number()) out.landmark_residuals_mm.push_back(v.get<double>());
    out.history = {out.ct_to_scan};
    return StageValue(std::make_shared<const RegistrationOutput>(std::move(out)));
}

}  // namespace

const StageDef& registration_stage() {
    static const StageDef def{
        StageId::Registration, deps, false, false, prepare, figures, write, read};
    return def;
}

}  // namespace crownprep::app
