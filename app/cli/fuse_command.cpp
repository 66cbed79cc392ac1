// crownprep fuse: the fusion stage (6): Laplacian fusion of a registered CT tooth with the scan
// crown.

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

namespace {

const char* kUsage =
    "usage: crownprep fuse --ct CT.stl --scan SCANCROWN.stl --transform T.json --out FUSED.stl\n"
    "                      [--pulp CTPULP.stl --pulp-out PULP.stl]\n"
    "  Maps CT into the scan frame with T.json's \"matrix\" (from `crownprep register`), then\n"
    "  deforms its crown onto the scan crown by Laplacian fusion; the roots stay the CT's.\n"
    "  FUSED.stl is in the scan frame. --pulp maps the CT pulp along. Prints a JSON summary\n"
    "  (counts, crown distances to the scan, folds).";

}  // namespace

int fuse_command(const Args& args) {
    auto parsed = parse_args(
        args, {"--ct", "--scan", "--transform", "--out", "--pulp", "--pulp-out"}, {"--help"});
    if (!parsed) return fail("fuse", parsed.error().message + "\n" + kUsage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    for (const char* req : {"--ct", "--scan", "--transform", "--out"})
        if (!parsed->get(req))
            return fail("fuse", std::string("missing ") + req + "\n" + kUsage, kExitUsage);
    if (!parsed->positional.empty())
        return fail("fuse", "unexpected argument '" + parsed->positional.front() + "'\n" + kUsage,
                    kExitUsage);
    if (parsed->get("--pulp").has_value() != parsed->get("--pulp-out").has_value())
        return fail("fuse", std::string("--pulp and --pulp-out go together\n") + kUsage,
                    kExitUsage);
    const std::vector<std::pair<std::string, std::filesystem::path>> inputs = {
        {"--ct", *parsed->get("--ct")},
        {"--scan", *parsed->get("--scan")},
        {"--transform", *parsed->get("--transform")},
        {"--pulp", parsed->get("--pulp").value_or("")}};
    if (auto ok = check_outputs({{"--out", *parsed->get("--out")},
                                 {"--pulp-out", parsed->get("--pulp-out").value_or("")}},
                                inputs);
        !ok)
        return fail("fuse", ok.error());

    auto T = app::stages::read_transform_file(*parsed->get("--transform"));
    if (!T) return fail("fuse", T.error());
    auto ct = geo::read_mesh(*parsed->get("--ct"));
    if (!ct) return fail("fuse", ct.error());
    auto scan = geo::read_mesh(*parsed->get("--scan"));
    if (!scan) return fail("fuse", scan.error());
    std::optional<geo::TriMesh> pulp;
    if (auto p = parsed->get("--pulp")) {
        auto m = geo::read_mesh(*p);
        if (!m) return fail("fuse", m.error());
        pulp = std::move(*m);
    }
    geo::Report report;
    auto r = app::run_fusion(*ct, pulp ? &*pulp : nullptr, *T, *scan, {}, report);
    if (!r) return fail("fuse", r.error());
    OutputBatch batch;
    if (auto w = batch.write(*parsed->get("--out"),
                             [&](const auto& p) { return geo::write_mesh(p, *r->tooth); });
        !w)
        return fail("fuse", w.error());
    if (r->pulp)
        if (auto w = batch.write(*parsed->get("--pulp-out"),
                                 [&](const auto& p) { return geo::write_mesh(p, *r->pulp); });
            !w)
            return fail("fuse", w.error());
    if (auto w = batch.commit(); !w) return fail("fuse", w.error());
    nlohmann::json j;
    j["out"] = *parsed->get("--out");
    j["constrained"] = r->constrained;
    j["anchored"] = r->anchored;
    j["crown_mean_distance_mm"] = r->crown_mean_distance_mm;
    j["crown_max_distance_mm"] = r->crown_max_distance_mm;
    j["flipped_faces"] = r->flipped_faces;
    j["warnings"] = report.warnings;
    std::puts(j.dump(2).c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
