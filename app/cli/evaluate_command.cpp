// crownprep evaluate: the evaluation stage (10), on any two meshes.

#include <cmath>
#include <cstdio>
#include <string>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/stage_flags.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

int evaluate_command(const Args& args) {
    const std::string usage =
        "usage: crownprep evaluate --before ORIGINAL.stl --after PREP.stl --out METRICS.json\n"
        "                          [--axis AXIS.json] [--design DESIGN.json] [--pulp PULP.stl]\n"
        "  Measures a full-crown preparation from the two meshes alone (made here or elsewhere,\n"
        "  or a scanned physical preparation): the untouched root, the shoulder's inner margin\n"
        "  and the long axis from it (the paper's method; --axis uses a given one), occlusal\n"
        "  depth along the axis on a uniform grid, shoulder width and convergence in the paper's\n"
        "  three sections 60 deg apart and around the whole circumference, thickness and undercut\n"
        "  maps, margin continuity, volumes, the distance to the pulp (--pulp).\n"
        "  DESIGN.json: "
        "{\"occlusal_reduction_mm\":..,\"shoulder_width_mm\":..,\"convergence_deg\":..}\n"
        "  (design's design.json works): with it every parameter also gets its absolute error.\n"
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, unrelated meshes), 3 failure";
    auto parsed = parse_args(args, {"--before", "--after", "--out", "--axis", "--design", "--pulp"},
                             {"--help"});
    if (!parsed) return fail("evaluate", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--before") || !parsed->get("--after") || !parsed->get("--out") ||
        !parsed->positional.empty())
        return fail("evaluate", "--before, --after and --out are required\n" + usage, kExitUsage);
    std::vector<std::pair<std::string, std::filesystem::path>> inputs;
    for (const char* f : {"--before", "--after", "--axis", "--design", "--pulp"})
        if (auto p = parsed->get(f)) inputs.emplace_back(f, *p);
    const std::string out = *parsed->get("--out");
    if (auto ok = check_outputs({{"--out", out}}, inputs); !ok) return fail("evaluate", ok.error());

    app::EvaluationInputs in;
    auto read = [](const std::string& file) -> geo::Result<app::MeshPtr> {
        auto m = geo::read_mesh(file);
        if (!m) return m.error();
        return app::MeshPtr(std::make_shared<const geo::TriMesh>(std::move(*m)));
    };
    auto before = read(*parsed->get("--before"));
    if (!before) return fail("evaluate", before.error());
    in.original = *before;
    auto after = read(*parsed->get("--after"));
    if (!after) return fail("evaluate", after.error());
    in.prepared = *after;
    if (auto p = parsed->get("--pulp")) {
        auto pulp = read(*p);
        if (!pulp) return fail("evaluate", pulp.error());
        in.pulp = *pulp;
    }
    if (auto a = parsed->get("--axis")) {
        auto axis = app::stages::read_axis_file(*a);
        if (!axis) return fail("evaluate", axis.error());
        in.axis = *axis;
    }
    geo::Report report;
    if (auto d = parsed->get("--design")) {
        auto design = geo::read_design_json(*d, &report);
        if (!design) return fail("evaluate", design.error());
        in.design_targets = *design;
    }
    auto ev = app::run_evaluation(in, {}, report);
    if (!ev) return fail("evaluate", ev.error());
    if (auto w = app::stages::write_json_file(out, ev->metrics); !w)
        return fail("evaluate", w.error());
    // One line per parameter for a reader; the file holds everything (a statistic of no values
    // is null there).
    auto num = [](const nlohmann::json& o, const char* k) {
        return o.is_object() && o.contains(k) && o[k].is_number() ? o[k].get<double>() : NAN;
    };
    for (const char* key : {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"}) {
        const auto& p = ev->metrics[key];
        std::printf("%-22s mean %.4f  sd %.4f  min %.4f  max %.4f", key, num(p, "mean"),
                    num(p, "sd"), num(p, "min"), num(p, "max"));
        if (p.contains("error") && p["error"].is_object())
            std::printf("  |error| mean %.4f max %.4f", num(p["error"], "mean"),
                        num(p["error"], "max"));
        std::printf("\n");
    }
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep evaluate: warning: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
