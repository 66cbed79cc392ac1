// crownprep margin: the margin stage (4): the gingival margin by heuristic search through picked
// points (or proposed from curvature), and the cut along it.

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

namespace {

/// `message` without the tracer's closing advice about hand-placed picks ("; place the picks in
/// order around the tooth"), which misleads when the picks were proposed.
std::string without_pick_advice(std::string message) {
    if (auto at = message.find("; place the picks"); at != std::string::npos) message.erase(at);
    return message;
}

}  // namespace

int margin_command(const Args& args) {
    const char* usage =
        "usage: crownprep margin --mesh MESH (--points \"x,y,z;x,y,z;...\" | --propose X,Y,Z)\n"
        "                        --out MARGIN.json [--crown CROWN.stl] [--rest REST.stl]\n"
        "  Traces the gingival margin through the picked points (at least 3, in order around the\n"
        "  tooth, mm) by heuristic search along the concave crease, closes and smooths it, and\n"
        "  writes MARGIN.json = {\"points\": [[x,y,z], ...], \"length_mm\"} (closed, ordered,\n"
        "  ~0.15 mm apart, on the surface).\n"
        "  --propose X,Y,Z  no picks: propose the margin from curvature around the crown "
        "containing\n"
        "                   this point (e.g. the central fossa), to accept or edit.\n"
        "  --crown/--rest   also cut the mesh along the margin and write the crown (the part away\n"
        "                   from the mesh boundary) and the rest.\n"
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, picks), 3 algorithm failure";
    auto parsed = parse_args(
        args, {"--mesh", "--points", "--propose", "--out", "--crown", "--rest"}, {"--help"});
    if (!parsed) return fail("margin", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    const bool propose = parsed->get("--propose").has_value();
    if (!parsed->get("--mesh") || propose == parsed->get("--points").has_value() ||
        !parsed->get("--out") || !parsed->positional.empty())
        return fail(
            "margin",
            std::string("--mesh, --out and one of --points or --propose are required\n") + usage,
            kExitUsage);
    const std::string mesh_file = *parsed->get("--mesh");
    if (auto ok = check_outputs({{"--out", *parsed->get("--out")},
                                 {"--crown", parsed->get("--crown").value_or("")},
                                 {"--rest", parsed->get("--rest").value_or("")}},
                                {{"--mesh", mesh_file}});
        !ok)
        return fail("margin", ok.error());
    std::optional<Eigen::Vector3d> hint;
    std::vector<app::ScanPoint> picks;
    if (propose) {
        auto h = parse_xyz(*parsed->get("--propose"), "--propose");
        if (!h) return fail("margin", h.error().message, kExitUsage);
        hint = Eigen::Vector3d((*h)[0], (*h)[1], (*h)[2]);
    } else {
        auto pts = parse_points(*parsed->get("--points"), "--points");
        if (!pts) return fail("margin", pts.error().message, kExitUsage);
        if (pts->size() < 3)
            return fail("margin",
                        "--points gives " + std::to_string(pts->size()) +
                            " points; give at least 3 (\"x,y,z;x,y,z;x,y,z\")",
                        kExitUsage);
        for (const auto& p : *pts) picks.push_back(app::ScanPoint{p});
    }
    geo::Report report;
    auto scan = app::run_scan({mesh_file, std::nullopt, true}, {}, report);
    if (!scan) return fail("margin", scan.error());
    if (propose) {
        auto p = app::propose_margin_picks(*scan, *hint);
        // A bad hint is the user's to move; any other failure is the proposal's, and the tracer's
        // advice about hand-placed picks does not apply to it.
        if (!p && p.error().message.find("the hint") != std::string::npos)
            return fail("margin",
                        geo::make_error(p.error().code, "--propose " + *parsed->get("--propose") +
                                                            ": " + p.error().message));
        if (!p) {
            const std::string why = without_pick_advice(p.error().message);
            return fail("margin",
                        geo::make_error(p.error().code,
                                        "--propose " + *parsed->get("--propose") +
                                            ": no usable margin proposed from curvature (" + why +
                                            "); trace it by hand: --points in order "
                                            "around the tooth"));
        }
        picks = std::move(*p);
    }
    auto line = app::run_margin(*scan->tracer, picks);
    if (!line && propose)
        // The tracer's advice is about hand-placed picks; here the picks were proposed.
        return fail("margin",
                    geo::make_error(line.error().code,
                                    "--propose " + *parsed->get("--propose") +
                                        ": the margin proposed from curvature is not usable (" +
                                        without_pick_advice(line.error().message) +
                                        "); trace it by hand: --points in order around the tooth"));
    if (!line) return fail("margin", line.error());
    // Cut before writing anything, so that a failed cut leaves no margin file behind either.
    std::optional<app::ScanCrownOutput> cut;
    if (parsed->get("--crown") || parsed->get("--rest")) {
        auto c = app::run_scan_crown(*scan->mesh, line->loop);
        if (!c) return fail("margin", c.error());
        cut = std::move(*c);
    }
    OutputBatch batch;
    if (auto c = parsed->get("--crown"))
        if (auto w =
                batch.write(*c, [&](const auto& p) { return geo::write_mesh(p, *cut->crown); });
            !w)
            return fail("margin", w.error());
    if (auto r = parsed->get("--rest"))
        if (auto w =
                batch.write(*r, [&](const auto& p) { return geo::write_mesh(p, *cut->gingiva); });
            !w)
            return fail("margin", w.error());
    const nlohmann::json j = {{"points", app::stages::points_json(line->loop)},
                              {"length_mm", line->length_mm}};
    if (auto w = batch.write(*parsed->get("--out"),
                             [&](const auto& p) { return app::stages::write_json_file(p, j); });
        !w)
        return fail("margin", w.error());
    if (auto w = batch.commit(); !w) return fail("margin", w.error());
    std::printf("{\"points\": %zu, \"length_mm\": %.4f}\n", line->loop.size(), line->length_mm);
    return kExitOk;
}

}  // namespace crownprep::cli
