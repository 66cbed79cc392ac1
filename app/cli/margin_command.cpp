// crownprep margin: gingival margin by heuristic search through picked points, and the cut along
// it.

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
        "usage: crownprep margin --mesh MESH --points \"x,y,z;x,y,z;...\" --out MARGIN.json\n"
        "                        [--crown CROWN.stl] [--rest REST.stl]\n"
        "  Traces the gingival margin through the picked points (at least 3, in order around the\n"
        "  tooth, mm) by heuristic search along the concave crease, closes and smooths it, and "
        "writes\n"
        "  MARGIN.json = {\"points\": [[x,y,z], ...]} (closed, ordered, ~0.15 mm apart, on the "
        "surface).\n"
        "  --crown/--rest  also cut the mesh along the margin and write the crown (the part away "
        "from\n"
        "                  the mesh boundary) and the rest.\n"
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, picks), 3 algorithm failure";
    auto parsed =
        parse_args(args, {"--mesh", "--points", "--out", "--crown", "--rest"}, {"--help"});
    if (!parsed) return fail("margin", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    if (!parsed->get("--mesh") || !parsed->get("--points") || !parsed->get("--out") ||
        !parsed->positional.empty())
        return fail("margin", std::string("--mesh, --points and --out are required\n") + usage,
                    kExitUsage);

    std::vector<Eigen::Vector3d> picks;
    {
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
    if (picks.size() < 3)
        return fail("margin",
                    "--points gives " + std::to_string(picks.size()) +
                        " points; give at least 3 (\"x,y,z;x,y,z;x,y,z\")",
                    kExitUsage);

    auto mesh = geo::read_mesh(*parsed->get("--mesh"));
    if (!mesh) return fail("margin", mesh.error().message, exit_code_for(mesh.error()));
    auto tracer = geo::MarginTracer::create(*mesh);
    if (!tracer) return fail("margin", tracer.error().message, exit_code_for(tracer.error()));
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
