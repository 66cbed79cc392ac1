// crownprep register: the registration stage (5): CT tooth -> scan from picked point pairs (or
// automatically), landmarks then ICP.

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "app/case/stage_runs.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

namespace {

const char* kUsage =
    "usage: crownprep register --moving CT.stl --fixed SCAN.stl\n"
    "                          (--moving-points \"x,y,z;...\" --fixed-points \"x,y,z;...\" | "
    "--auto)\n"
    "                          --out T.json [--aligned OUT.stl]\n"
    "  Finds the rigid motion that puts MOVING (the CT tooth, CT frame) onto FIXED (the dental\n"
    "  model scan, or its cut crown): a least-squares fit of the picked pairs (>= 3, mm, same "
    "order\n"
    "  on both, each within 2 mm of its mesh; inconsistent pairs are named in a warning), then "
    "ICP\n"
    "  of the CT tooth with the scan cropped around it (a crop that shrinks 3 -> 0.15 mm), so the\n"
    "  whole scan works and no margin is needed. --auto: no picks, a global search first (cusp\n"
    "  tips, the occlusal direction, the tooth's axis; check the result when \"confident\" is "
    "false\n"
    "  or the score is below 0.5, and correct it with picks).\n"
    "  T.json: {\"matrix\": 4x4 row-major moving->fixed, \"rms_mm\", \"iterations\", \"overlap\",\n"
    "  \"converged\", \"normal_offset_mm\", \"automatic\", \"score\", \"confident\", "
    "\"landmark_rms_mm\",\n"
    "  \"landmark_residuals_mm\"}.\n"
    "  --aligned OUT.stl    also write MOVING transformed into the fixed frame\n"
    "  exit codes: 0 ok, 1 usage, 2 bad input (file, picks), 3 registration failed";

}  // namespace

int register_command(const Args& args) {
    auto parsed = parse_args(
        args, {"--moving", "--fixed", "--moving-points", "--fixed-points", "--out", "--aligned"},
        {"--help", "--auto"});
    if (!parsed) return fail("register", parsed.error().message + "\n" + kUsage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    const bool automatic = parsed->has("--auto");
    for (const char* req : {"--moving", "--fixed", "--out"})
        if (!parsed->get(req))
            return fail("register", std::string("missing ") + req + "\n" + kUsage, kExitUsage);
    if (automatic == (parsed->get("--moving-points") || parsed->get("--fixed-points")))
        return fail("register",
                    std::string(automatic ? "--auto takes no points"
                                          : "give --moving-points and --fixed-points, or --auto") +
                        "\n" + kUsage,
                    kExitUsage);
    if (!automatic && !(parsed->get("--moving-points") && parsed->get("--fixed-points")))
        return fail("register",
                    std::string("give both --moving-points and --fixed-points\n") + kUsage,
                    kExitUsage);
    if (!parsed->positional.empty())
        return fail("register",
                    "unexpected argument '" + parsed->positional.front() + "'\n" + kUsage,
                    kExitUsage);
    const std::string moving_file = *parsed->get("--moving"), fixed_file = *parsed->get("--fixed");
    if (auto ok = check_outputs({{"--out", *parsed->get("--out")},
                                 {"--aligned", parsed->get("--aligned").value_or("")}},
                                {{"--moving", moving_file}, {"--fixed", fixed_file}});
        !ok)
        return fail("register", ok.error());

    app::RegistrationInputs in;
    in.record_history = false;
    if (!automatic) {
        auto mp = parse_points(*parsed->get("--moving-points"), "--moving-points");
        if (!mp) return fail("register", mp.error().message, kExitUsage);
        auto fp = parse_points(*parsed->get("--fixed-points"), "--fixed-points");
        if (!fp) return fail("register", fp.error().message, kExitUsage);
        for (const auto& p : *mp) in.ct_points.push_back(app::CtPoint{p});
        for (const auto& p : *fp) in.scan_points.push_back(app::ScanPoint{p});
    }
    auto moving = geo::read_mesh(moving_file);
    if (!moving) return fail("register", moving.error());
    auto fixed = geo::read_mesh(fixed_file);
    if (!fixed) return fail("register", fixed.error());
    in.ct_tooth = std::make_shared<const geo::TriMesh>(std::move(*moving));
    in.scan = std::make_shared<const geo::TriMesh>(std::move(*fixed));

    geo::Report report;
    auto r = app::run_registration(in, {}, report);
    if (!r) return fail("register", r.error());
    nlohmann::json j;
    const Eigen::Matrix4d M = r->ct_to_scan.matrix();
    j["matrix"] = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) j["matrix"].push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
    j["rms_mm"] = r->rms_mm;
    j["iterations"] = r->iterations;
    j["overlap"] = r->overlap;
    j["converged"] = r->converged;
    j["normal_offset_mm"] = r->normal_offset_mm;
    j["automatic"] = r->automatic;
    j["score"] = r->score;
    j["confident"] = r->confident;
    j["landmark_rms_mm"] = r->landmark_rms_mm;
    j["landmark_residuals_mm"] = r->landmark_residuals_mm;
    j["warnings"] = report.warnings;
    const std::string text = j.dump(2) + "\n";
    OutputBatch batch;
    if (auto out = parsed->get("--aligned")) {
        geo::TriMesh aligned = *in.ct_tooth;
        for (auto v : aligned.vertices())
            aligned.set_point(v, geo::to_point(r->ct_to_scan * geo::to_eigen(aligned.point(v))));
        aligned.update_normals();
        if (auto w = batch.write(*out, [&](const auto& p) { return geo::write_mesh(p, aligned); });
            !w)
            return fail("register", w.error());
    }
    if (auto w = batch.write(*parsed->get("--out"),
                             [&](const auto& p) { return geo::write_text_atomically(p, text); });
        !w)
        return fail("register", w.error());
    if (auto w = batch.commit(); !w) return fail("register", w.error());
    std::fputs(text.c_str(), stdout);
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep register: warning: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
