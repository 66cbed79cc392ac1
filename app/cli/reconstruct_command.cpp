// crownprep reconstruct: the CT tooth stage (3) on a DICOM series or volume file.

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "app/case/stage_runs.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/output_batch.h"
#include "app/cli/stage_flags.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::cli {

namespace {
/// Coarser than this (mm) and a tooth is under ~20 voxels across: the surface loses its shape.
constexpr double kToothVoxelMm = 0.5;
}  // namespace

int reconstruct_command(const Args& args) {
    const std::string usage =
        "usage: crownprep reconstruct --dicom DIR|FILE --out TOOTH.stl [--seed X,Y,Z] [--pulp "
        "PULP.stl]\n"
        "                             [--series UID] [--iso HU] [--enamel HU] [--smooth N]\n"
        "  Segments one tooth from a CT/CBCT and writes its closed outer surface (patient mm, the\n"
        "  CT frame). The same stage as `crownprep run` and the window's CBCT tool.\n"
        "  --dicom DIR    a DICOM series folder (the one with most slices), or a NRRD / NIfTI "
        "file\n"
        "  --out FILE     .stl .ply .obj .off .gltf .glb, written atomically\n"
        "  --seed X,Y,Z   a point inside the tooth (patient mm); default: in the largest enamel\n"
        "                 component\n"
        "  --pulp FILE    also write the pulp cavity (closed) when the segmentation finds one\n"
        "  --series UID   the SeriesInstanceUID to read when DIR holds several ('crownprep info "
        "DIR')\n" +
        parameter_flags_help(app::StageId::CtTooth) +
        "  Prints a JSON summary: faces, vertices, volume_mm3, closed, seed, seconds.";
    auto with_value = parameter_flags(app::StageId::CtTooth);
    with_value.insert({"--dicom", "--out", "--seed", "--series", "--pulp"});
    auto parsed = parse_args(args, with_value, {"--help"});
    if (!parsed) return fail("reconstruct", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--dicom") || !parsed->get("--out") || !parsed->positional.empty())
        return fail("reconstruct", "--dicom and --out are required\n" + usage, kExitUsage);
    app::CtToothInputs in;
    if (auto ok = read_parameter_flags(*parsed, app::StageId::CtTooth, in.parameters); !ok)
        return fail("reconstruct", ok.error().message, kExitUsage);
    if (auto s = parsed->get("--seed")) {
        auto xyz = parse_xyz(*s, "--seed");
        if (!xyz) return fail("reconstruct", xyz.error().message, kExitUsage);
        in.seed = app::CtPoint{Eigen::Vector3d((*xyz)[0], (*xyz)[1], (*xyz)[2])};
    }
    const std::string dicom = *parsed->get("--dicom"), out = *parsed->get("--out");
    if (auto ok = check_outputs({{"--out", out}, {"--pulp", parsed->get("--pulp").value_or("")}},
                                {{"--dicom", dicom}});
        !ok)
        return fail("reconstruct", ok.error());

    const auto t0 = std::chrono::steady_clock::now();
    geo::Report report;
    geo::Result<geo::Volume> volume = geo::make_error(geo::ErrorCode::Internal, "not read");
    if (auto uid = parsed->get("--series")) {
        geo::DicomReadOptions read_options;
        read_options.series_uid = *uid;
        volume = geo::read_dicom_series(dicom, &report, read_options);
    } else {
        volume = geo::read_volume(dicom, &report);
    }
    if (!volume) {
        geo::Error e = volume.error();
        std::error_code ec;
        if (std::filesystem::is_regular_file(dicom, ec) && !geo::is_volume_file(dicom) &&
            !geo::looks_like_dicom(dicom))
            e.message += unreadable_hint(dicom);
        return fail("reconstruct", e);
    }
    // A medical CT of the head reads and segments, but at its 1 mm x 3 mm voxels a tooth is a
    // few voxels across: say so, since the surface will look plausible and be coarse.
    if (const double coarsest = volume->spacing_mm.maxCoeff(); coarsest > kToothVoxelMm) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "the voxels are %.2f x %.2f x %.2f mm: a molar (about 10 mm) spans only "
                      "about %.0f of them; dental CBCT has 0.1-0.4 mm voxels, so this surface is "
                      "coarse (a medical CT rather than a dental CBCT?)",
                      volume->spacing_mm.x(), volume->spacing_mm.y(), volume->spacing_mm.z(),
                      10.0 / coarsest);
        report.warn(buf);
    }
    const std::array<int, 3> dims = volume->dims;
    in.volume = std::make_shared<const geo::Volume>(std::move(*volume));
    auto tooth = app::run_ct_tooth(in, {}, report);
    if (!tooth) return fail("reconstruct", tooth.error());
    if (tooth->seed_automatic)
        std::fprintf(stderr,
                     "crownprep reconstruct: no --seed given; seeded in the largest enamel "
                     "component at %.2f,%.2f,%.2f mm\n",
                     tooth->seed.mm.x(), tooth->seed.mm.y(), tooth->seed.mm.z());
    OutputBatch batch;
    if (auto p = parsed->get("--pulp")) {
        if (!tooth->pulp)
            report.warn(
                "no pulp cavity found (none enclosed at this threshold): --pulp not written");
        else if (auto w = batch.write(
                     *p, [&](const auto& f) { return geo::write_mesh(f, *tooth->pulp); });
                 !w)
            return fail("reconstruct", w.error());
    }
    if (auto w = batch.write(out, [&](const auto& f) { return geo::write_mesh(f, *tooth->tooth); });
        !w)
        return fail("reconstruct", w.error());
    if (auto w = batch.commit(); !w) return fail("reconstruct", w.error());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep reconstruct: warning: %s\n", w.c_str());
    const geo::MeshInfo info = geo::analyze_mesh(*tooth->tooth);
    nlohmann::json j = {{"out", out},
                        {"faces", info.faces},
                        {"vertices", info.vertices},
                        {"volume_mm3", info.volume_mm3 ? *info.volume_mm3 : 0.0},
                        {"closed", info.closed},
                        {"pulp", tooth->pulp != nullptr},
                        {"iso_hu", in.parameters.get(app::ParamId::IsoHu)},
                        {"seed_mm", {tooth->seed.mm.x(), tooth->seed.mm.y(), tooth->seed.mm.z()}},
                        {"seed_auto", tooth->seed_automatic},
                        {"seed_from", tooth->seed_from},
                        {"dims", dims},
                        {"warnings", report.warnings.size()},
                        {"seconds", seconds}};
    std::puts(j.dump(2).c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
