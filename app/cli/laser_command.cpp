// crownprep laser and crownprep ablate: the laser path (11) and ablation (12) stages.

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "app/case/stage_runs.h"
#include "app/case/stages/stage_common.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "app/cli/stage_flags.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"
#include "geometry/laser/path_json.h"

namespace crownprep::cli {

namespace {

geo::Result<app::MeshPtr> read_mesh_ptr(const std::string& file) {
    auto m = geo::read_mesh(file);
    if (!m) return m.error();
    return app::MeshPtr(std::make_shared<const geo::TriMesh>(std::move(*m)));
}

}  // namespace

int laser_command(const Args& args) {
    const std::string usage =
        "usage: crownprep laser --before ORIGINAL.stl --after PREP.stl --axis AXIS.json --out "
        "PATH.json\n"
        "                       [--enamel ENAMEL.stl] [--preset NAME] [--spot-um 38 --overlap 0.5\n"
        "                       --speed-mm-s 1900 --rate-khz 100 --layer-mm 0.1]\n"
        "                       [--finish-rounds 0]\n"
        "  Plans the ultra-short-pulse laser job that removes what lies inside ORIGINAL and "
        "outside\n"
        "  PREP: focal layers along one beam direction (within 20 deg of the axis, checked to "
        "reach\n"
        "  every removed point without crossing tooth that stays), each a clearance contour and a\n"
        "  hatch rotated between layers, laser off during jumps; prints the time estimate.\n"
        "  --enamel: a closed mesh whose inside is enamel (e.g. run's enamel.stl, from the CBCT);\n"
        "  without it the enamel is a fixed thickness under the original's surface.\n"
        "  --finish-rounds N: the main job guards the enamel-dentine junction, then N finishing\n"
        "  jobs, each planned from a scan of the simulated result, follow it in the same path\n"
        "  (at the chair the robot plans them from its own scans; these predict them).\n"
        "  Presets: " +
        preset_names(app::PresetKind::Laser) +
        ". PATH.json: parameters, time_s, length_mm,\n"
        "  volume_mm3, pulses, layers [{index, focus, direction, polylines [{laser, points}]}] "
        "(mm).\n" +
        parameter_flags_help(app::StageId::LaserPath) +
        "  exit codes: 0 ok, 1 usage, 2 bad input (file, parameters), 3 failure";
    auto with_value = parameter_flags(app::StageId::LaserPath);
    with_value.insert({"--before", "--after", "--axis", "--out", "--preset", "--enamel"});
    auto parsed = parse_args(args, with_value, {"--help"});
    if (!parsed) return fail("laser", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--before") || !parsed->get("--after") || !parsed->get("--axis") ||
        !parsed->get("--out") || !parsed->positional.empty())
        return fail("laser", "--before, --after, --axis and --out are required\n" + usage,
                    kExitUsage);
    app::ParameterValues values;
    if (auto ok = apply_preset_flag(*parsed, app::PresetKind::Laser, values); !ok)
        return fail("laser", ok.error().message, kExitUsage);
    if (auto ok = read_parameter_flags(*parsed, app::StageId::LaserPath, values); !ok)
        return fail("laser", ok.error().message, kExitUsage);
    const std::string out = *parsed->get("--out");
    if (auto ok =
            check_outputs({{"--out", out}}, {{"--before", *parsed->get("--before")},
                                             {"--after", *parsed->get("--after")},
                                             {"--axis", *parsed->get("--axis")},
                                             {"--enamel", parsed->get("--enamel").value_or("")}});
        !ok)
        return fail("laser", ok.error());
    app::LaserPathInputs in;
    auto before = read_mesh_ptr(*parsed->get("--before"));
    if (!before) return fail("laser", before.error());
    in.original = *before;
    auto after = read_mesh_ptr(*parsed->get("--after"));
    if (!after) return fail("laser", after.error());
    in.prepared = *after;
    if (auto e = parsed->get("--enamel")) {
        auto enamel = read_mesh_ptr(*e);
        if (!enamel) return fail("laser", enamel.error());
        in.enamel = *enamel;
    }
    auto axis = app::stages::read_axis_file(*parsed->get("--axis"));
    if (!axis) return fail("laser", axis.error());
    in.axis = *axis;
    in.parameters = values;
    geo::Report report;
    auto path = app::run_laser_path(in, {}, report);
    if (!path) return fail("laser", path.error());
    if (auto w = geo::write_text_atomically(out, geo::path_to_json(*path->path)); !w)
        return fail("laser", w.error());
    std::printf(
        "{\"time_s\": %.1f, \"time_min\": %.2f, \"length_mm\": %.1f, \"volume_mm3\": %.3f, "
        "\"pulses\": %llu, \"layers\": %d, \"beam_tilt_deg\": %.2f, \"unreachable_mm3\": %.4f, "
        "\"enamel\": \"%s\", \"finishing_jobs\": %d, \"main_layers\": %d}\n",
        path->time_s, path->time_s / 60.0, path->length_mm, path->volume_mm3,
        static_cast<unsigned long long>(path->pulses), path->layers, path->tilt_deg,
        path->unreachable_mm3, in.enamel ? "mesh" : "fixed thickness", path->finishing_jobs(),
        path->main_layers());
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep laser: warning: %s\n", w.c_str());
    return kExitOk;
}

int ablate_command(const Args& args) {
    const std::string usage =
        "usage: crownprep ablate --tooth ORIGINAL.stl --path PATH.json --out RESULT.stl\n"
        "                        [--design PREP.stl] [--enamel ENAMEL.stl] [--report REPORT.json]\n"
        "                        [--voxel-mm 0.02] [--noise-mm 0] [--axis AXIS.json]\n"
        "                        [--targets DESIGN.json]\n"
        "  Simulates the laser job pass by pass (dexels along the beam; each pass removes a\n"
        "  Gaussian track of the material model's depth) and writes the resulting tooth. With\n"
        "  --design: residual (left that should go) and over-ablation (removed that should stay),\n"
        "  volume and largest thickness, and over the design's floors (occlusal surface,\n"
        "  shoulder) the share beyond one layer of residual and one pass of over-cut, with\n"
        "  99th percentiles. --noise-mm: the robot's position error (sigma; the focus\n"
        "  error is twice it), 0 = ideal robot. With --design the result is also measured by\n"
        "  the evaluator like any preparation (\"measured\": occlusal reduction, shoulder width,\n"
        "  convergence), about --axis (else the one it finds) and against --targets (design's\n"
        "  design.json) when given.\n"
        "  REPORT.json: removed_mm3, residual {volume_mm3, max_mm}, over_ablation {..}, floors\n"
        "  {area_mm2, residual_beyond, residual_p99_mm, over_beyond, over_p99_mm, ..}, time_s,\n"
        "  pulses.\n" +
        parameter_flags_help(app::StageId::Ablation) +
        "  exit codes: 0 ok, 1 usage, 2 bad input, 3 failure";
    auto with_value = parameter_flags(app::StageId::Ablation);
    with_value.insert(
        {"--tooth", "--path", "--out", "--design", "--report", "--enamel", "--axis", "--targets"});
    auto parsed = parse_args(args, with_value, {"--help"});
    if (!parsed) return fail("ablate", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--tooth") || !parsed->get("--path") || !parsed->get("--out") ||
        !parsed->positional.empty())
        return fail("ablate", "--tooth, --path and --out are required\n" + usage, kExitUsage);
    app::ParameterValues values;
    if (auto ok = read_parameter_flags(*parsed, app::StageId::Ablation, values); !ok)
        return fail("ablate", ok.error().message, kExitUsage);
    std::vector<std::pair<std::string, std::filesystem::path>> inputs = {
        {"--tooth", *parsed->get("--tooth")}, {"--path", *parsed->get("--path")}};
    if (auto d = parsed->get("--design")) inputs.emplace_back("--design", *d);
    if (auto e = parsed->get("--enamel")) inputs.emplace_back("--enamel", *e);
    if (auto a = parsed->get("--axis")) inputs.emplace_back("--axis", *a);
    if (auto t = parsed->get("--targets")) inputs.emplace_back("--targets", *t);
    const std::string out = *parsed->get("--out");
    if (auto ok = check_outputs(
            {{"--out", out}, {"--report", parsed->get("--report").value_or("")}}, inputs);
        !ok)
        return fail("ablate", ok.error());

    app::AblationInputs in;
    auto tooth = read_mesh_ptr(*parsed->get("--tooth"));
    if (!tooth) return fail("ablate", tooth.error());
    in.original = *tooth;
    auto path = geo::read_path_file(*parsed->get("--path"));
    if (!path) return fail("ablate", path.error());
    in.path = std::make_shared<const geo::LaserPath>(std::move(*path));
    if (auto d = parsed->get("--design")) {
        auto design = read_mesh_ptr(*d);
        if (!design) return fail("ablate", design.error());
        in.design = *design;
    }
    if (auto e = parsed->get("--enamel")) {
        auto enamel = read_mesh_ptr(*e);
        if (!enamel) return fail("ablate", enamel.error());
        in.enamel = *enamel;
    }
    in.voxel_mm = values.get(app::ParamId::AblationVoxelMm);
    in.noise_mm = values.get(app::ParamId::RobotNoiseMm);
    geo::Report report;
    if (auto a = parsed->get("--axis")) {
        auto axis = app::stages::read_axis_file(*a);
        if (!axis) return fail("ablate", axis.error());
        in.axis = *axis;
    }
    if (auto t = parsed->get("--targets")) {
        auto design = geo::read_design_json(*t, &report);
        if (!design) return fail("ablate", design.error());
        in.design_targets = *design;
    }
    auto result = app::run_ablation(in, {}, report);
    if (!result) return fail("ablate", result.error());
    OutputBatch batch;
    if (auto w =
            batch.write(out, [&](const auto& p) { return geo::write_mesh(p, *result->surface); });
        !w)
        return fail("ablate", w.error());
    if (auto r = parsed->get("--report"))
        if (auto w = batch.write(
                *r, [&](const auto& p) { return app::stages::write_json_file(p, result->report); });
            !w)
            return fail("ablate", w.error());
    if (auto w = batch.commit(); !w) return fail("ablate", w.error());
    std::printf("%s\n", result->report.dump().c_str());
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep ablate: warning: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
