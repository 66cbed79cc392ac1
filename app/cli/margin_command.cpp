// crownprep margin: gingival margin by heuristic search through picked points, and the cut along
// it.

#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/cut/cut_along_polyline.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/margin/propose_margin.h"

namespace crownprep::cli {

namespace {

int exit_code_for(const geo::Error& e) {
    return e.code == geo::ErrorCode::Io || e.code == geo::ErrorCode::InvalidInput ||
                   e.code == geo::ErrorCode::Unsupported
               ? kExitBadInput
               : kExitFailure;
}

}  // namespace

int margin_command(const Args& args) {
    const char* usage =
        "usage: crownprep margin --mesh MESH (--points \"x,y,z;x,y,z;...\" | --propose X,Y,Z)\n"
        "                        --out MARGIN.json [--crown CROWN.stl] [--rest REST.stl]\n"
        "  Traces the gingival margin through the picked points (at least 3, in order around the\n"
        "  tooth, mm) by heuristic search along the concave crease, closes and smooths it, and "
        "writes\n"
        "  MARGIN.json = {\"points\": [[x,y,z], ...]} (closed, ordered, ~0.15 mm apart, on the "
        "surface).\n"
        "  --propose X,Y,Z  no picks: propose the margin from curvature around the crown "
        "containing\n"
        "                  this point (e.g. the central fossa), to accept or edit.\n"
        "  --crown/--rest  also cut the mesh along the margin and write the crown (the part away "
        "from\n"
        "                  the mesh boundary) and the rest.\n"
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
    std::optional<Eigen::Vector3d> hint;
    if (propose) {
        auto h = parse_xyz(*parsed->get("--propose"), "--propose");
        if (!h) return fail("margin", h.error().message, kExitUsage);
        hint = Eigen::Vector3d((*h)[0], (*h)[1], (*h)[2]);
    }

    std::vector<Eigen::Vector3d> picks;
    if (!propose) {
        std::stringstream ss(*parsed->get("--points"));
        std::string item;
        int index = 0;
        while (std::getline(ss, item, ';')) {
            ++index;
            if (item.find_first_not_of(" \t") == std::string::npos) continue;
            auto p = parse_xyz(item, "--points point " + std::to_string(index));
            if (!p) return fail("margin", p.error().message, kExitUsage);
            picks.emplace_back((*p)[0], (*p)[1], (*p)[2]);
        }
    }
    if (!propose && picks.size() < 3)
        return fail("margin",
                    "--points gives " + std::to_string(picks.size()) +
                        " points; give at least 3 (\"x,y,z;x,y,z;x,y,z\")",
                    kExitUsage);

    auto mesh = geo::read_mesh(*parsed->get("--mesh"));
    if (!mesh) return fail("margin", mesh.error().message, exit_code_for(mesh.error()));
    auto tracer = geo::MarginTracer::create(*mesh);
    if (!tracer) return fail("margin", tracer.error().message, exit_code_for(tracer.error()));
    if (propose) {
        auto proposed = geo::propose_margin(*tracer, geo::to_arrays(*mesh), *hint);
        if (!proposed)
            return fail("margin", proposed.error().message, exit_code_for(proposed.error()));
        // The proposal is a traced loop already; re-tracing through a dozen of its points gives the
        // same smoothing and spacing as picks would.
        const std::size_t step = std::max<std::size_t>(1, proposed->size() / 12);
        for (std::size_t i = 0; i < proposed->size(); i += step) picks.push_back((*proposed)[i]);
    }
    auto line = tracer->trace_closed(picks);
    if (!line) return fail("margin", line.error().message, exit_code_for(line.error()));

    // Cut before writing anything, so that a failed cut leaves no margin file behind either.
    std::optional<geo::CutResult> cut;
    if (parsed->get("--crown") || parsed->get("--rest")) {
        auto c = geo::cut_along_polyline(*mesh, line->points);
        if (!c) return fail("margin", c.error().message, exit_code_for(c.error()));
        cut = std::move(*c);
    }

    nlohmann::json j;
    j["points"] = nlohmann::json::array();
    for (const auto& p : line->points) j["points"].push_back({p.x(), p.y(), p.z()});
    j["length_mm"] = line->length_mm;
    auto written = geo::write_text_atomically(*parsed->get("--out"), j.dump(1) + "\n");
    if (!written) return fail("margin", written.error().message, kExitBadInput);
    if (auto c = parsed->get("--crown")) {
        auto w = geo::write_mesh(*c, cut->crown);
        if (!w) return fail("margin", w.error().message, exit_code_for(w.error()));
    }
    if (auto r = parsed->get("--rest")) {
        auto w = geo::write_mesh(*r, cut->rest);
        if (!w) return fail("margin", w.error().message, exit_code_for(w.error()));
    }
    std::printf("{\"points\": %zu, \"length_mm\": %.4f}\n", line->points.size(), line->length_mm);
    return kExitOk;
}

}  // namespace crownprep::cli
