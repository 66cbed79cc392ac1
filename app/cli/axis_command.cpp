// crownprep axis: the long-axis stage (7).

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/stage_flags.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

int axis_command(const Args& args) {
    const std::string usage =
        "usage: crownprep axis --mesh MESH [--origin x,y,z] [--occlusal x,y,z] --out AXIS.json "
        "[--layers N]\n"
        "  Long axis of a tooth: geodesic distance (heat method) from an origin on the crown,\n"
        "  stratified into N layers, a line fitted through the centres of the occlusal 65 % of them,\n"
        "  pointing occlusally; the origin moves to where the line through the crown's centre (its\n"
        "  widest cross-section) leaves the crown until it settles, so any origin on the occlusal\n"
        "  half gives the same axis. Without --origin: where the occlusal direction\n"
        "  (--occlusal, default +z) through the tooth's centre meets the crown.\n"
        "  Writes AXIS.json = {\"origin\": [x,y,z], \"direction\": [x,y,z], ...} (mm, unit).\n" +
        parameter_flags_help(app::StageId::Axis) +
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, origin), 3 algorithm failure";
    auto with_value = parameter_flags(app::StageId::Axis);
    with_value.insert({"--mesh", "--origin", "--occlusal", "--out"});
    auto parsed = parse_args(args, with_value, {"--help"});
    if (!parsed) return fail("axis", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--mesh") || !parsed->get("--out") || !parsed->positional.empty())
        return fail("axis", "--mesh and --out are required\n" + usage, kExitUsage);
    app::ParameterValues values;
    if (auto ok = read_parameter_flags(*parsed, app::StageId::Axis, values); !ok)
        return fail("axis", ok.error().message, kExitUsage);
    app::AxisInputs in;
    in.layers = values.get_int(app::ParamId::AxisLayers);
    if (auto o = parsed->get("--origin")) {
        auto xyz = parse_xyz(*o, "--origin");
        if (!xyz) return fail("axis", xyz.error().message, kExitUsage);
        in.origin = app::ScanPoint{Eigen::Vector3d((*xyz)[0], (*xyz)[1], (*xyz)[2])};
    }
    if (auto o = parsed->get("--occlusal")) {
        auto xyz = parse_xyz(*o, "--occlusal");
        if (!xyz) return fail("axis", xyz.error().message, kExitUsage);
        in.occlusal = Eigen::Vector3d((*xyz)[0], (*xyz)[1], (*xyz)[2]);
        if (!(in.occlusal.norm() > 1e-9))
            return fail("axis", "--occlusal must not be zero", kExitUsage);
        in.occlusal.normalize();
    }
    const std::string mesh_file = *parsed->get("--mesh");
    if (auto ok = check_outputs({{"--out", *parsed->get("--out")}}, {{"--mesh", mesh_file}}); !ok)
        return fail("axis", ok.error());
    auto mesh = geo::read_mesh(mesh_file);
    if (!mesh) return fail("axis", mesh.error());
    in.tooth = std::make_shared<const geo::TriMesh>(std::move(*mesh));
    geo::Report report;
    auto axis = app::run_axis(in, {}, report);
    if (!axis && !in.origin && axis.error().message.rfind("Long axis: no origin picked", 0) == 0)
        // The stage speaks to the window ("click the central fossa"); say it in flags.
        return fail(
            "axis",
            geo::make_error(axis.error().code,
                            "no --origin given, and the line along the occlusal direction "
                            "(--occlusal, default +z) through the tooth's centre meets no crown: "
                            "give --origin x,y,z near the central fossa, or the right --occlusal"));
    if (!axis) return fail("axis", axis.error());
    using app::stages::point_json;
    nlohmann::json j;
    j["origin"] = point_json(axis->axis.origin);
    j["direction"] = point_json(axis->axis.direction);
    j["origin_used"] = point_json(axis->origin_used.mm);
    j["layers"] = in.layers;
    j["iterations"] = axis->iterations;
    j["fit_rms_mm"] = axis->rms_mm;
    if (auto w = app::stages::write_json_file(*parsed->get("--out"), j); !w)
        return fail("axis", w.error());
    std::printf("%s\n", j.dump().c_str());
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep axis: warning: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
