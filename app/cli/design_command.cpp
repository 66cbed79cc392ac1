// crownprep design: the preparation stage (9).

#include <cstdio>
#include <string>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "app/cli/stage_flags.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

int design_command(const Args& args) {
    const std::string usage =
        "usage: crownprep design --tooth FUSED.stl --margin MARGIN.json --axis AXIS.json --out "
        "PREP.stl\n"
        "                        [--preset NAME] [--occlusal MM --shoulder MM --convergence DEG "
        "...]\n"
        "                        [--pulp PULP.stl] [--design-json DESIGN.json]\n"
        "  Parametric full-crown preparation: a shoulder ledge perpendicular to the long axis "
        "from\n"
        "  the margin inward, axial walls converging by the total angle, the occlusal surface\n"
        "  reduced along the axis; the root below the margin unchanged. The preset is applied\n"
        "  first, then the flags. Presets: " +
        preset_names(app::PresetKind::Design) +
        ".\n"
        "  Writes PREP.stl (closed) and DESIGN.json (parameters and the design's figures; default\n"
        "  beside PREP.stl as PREP.design.json).\n" +
        parameter_flags_help(app::StageId::Preparation) +
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, parameters, impossible design), 3 failure";
    auto with_value = parameter_flags(app::StageId::Preparation);
    with_value.insert(
        {"--tooth", "--margin", "--axis", "--out", "--preset", "--pulp", "--design-json"});
    auto parsed = parse_args(args, with_value, {"--help"});
    if (!parsed) return fail("design", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--tooth") || !parsed->get("--margin") || !parsed->get("--axis") ||
        !parsed->get("--out") || !parsed->positional.empty())
        return fail("design", "--tooth, --margin, --axis and --out are required\n" + usage,
                    kExitUsage);
    app::ParameterValues values;
    if (auto ok = apply_preset_flag(*parsed, app::PresetKind::Design, values); !ok)
        return fail("design", ok.error().message, kExitUsage);
    if (auto ok = read_parameter_flags(*parsed, app::StageId::Preparation, values); !ok)
        return fail("design", ok.error().message, kExitUsage);
    const std::string out = *parsed->get("--out");
    const std::string design_out =
        parsed->get("--design-json")
            .value_or((std::filesystem::path(out).replace_extension("").string() + ".design.json"));
    std::vector<std::pair<std::string, std::filesystem::path>> inputs = {
        {"--tooth", *parsed->get("--tooth")},
        {"--margin", *parsed->get("--margin")},
        {"--axis", *parsed->get("--axis")}};
    if (auto p = parsed->get("--pulp")) inputs.emplace_back("--pulp", *p);
    if (auto ok = check_outputs({{"--out", out}, {"--design-json", design_out}}, inputs); !ok)
        return fail("design", ok.error());

    app::PreparationInputs in;
    auto tooth = geo::read_mesh(*parsed->get("--tooth"));
    if (!tooth) return fail("design", tooth.error());
    in.tooth = std::make_shared<const geo::TriMesh>(std::move(*tooth));
    if (auto p = parsed->get("--pulp")) {
        auto pulp = geo::read_mesh(*p);
        if (!pulp) return fail("design", pulp.error());
        in.pulp = std::make_shared<const geo::TriMesh>(std::move(*pulp));
    }
    auto margin = app::stages::read_margin_file(*parsed->get("--margin"));
    if (!margin) return fail("design", margin.error());
    in.margin = std::move(*margin);
    auto axis = app::stages::read_axis_file(*parsed->get("--axis"));
    if (!axis) return fail("design", axis.error());
    in.axis = *axis;
    in.parameters = values;
    geo::Report report;
    auto prep = app::run_preparation(in, {}, report);
    if (!prep) return fail("design", prep.error());
    const nlohmann::json j = app::design_json(*prep, values);
    OutputBatch batch;
    if (auto w = batch.write(out, [&](const auto& p) { return geo::write_mesh(p, *prep->tooth); });
        !w)
        return fail("design", w.error());
    if (auto w = batch.write(design_out,
                             [&](const auto& p) { return app::stages::write_json_file(p, j); });
        !w)
        return fail("design", w.error());
    if (auto w = batch.commit(); !w) return fail("design", w.error());
    std::printf("%s\n", j.dump().c_str());
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep design: warning: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
