// crownprep reconstruct: DICOM series -> segmented tooth surface (stage 3 of the pipeline).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"
#include "geometry/volume/segmentation.h"

namespace crownprep::cli {

namespace {

constexpr const char* kUsage =
    "usage: crownprep reconstruct --dicom DIR|FILE --out TOOTH.stl [--seed X,Y,Z] [--iso HU] "
    "[--smooth N]\n"
    "                             [--keep-pulp] [--faces N] [--opening R] [--series UID]\n"
    "  Segments one tooth from a CT/CBCT DICOM series and writes its closed surface (patient mm).\n"
    "  --dicom DIR    folder with the series (the one with most slices), or a NRRD / NIfTI\n"
    "                 volume file (.nrrd .nhdr .nii .nii.gz)\n"
    "  --out FILE     .stl .ply .obj .off .gltf .glb, written atomically\n"
    "  --seed X,Y,Z   a point inside the tooth (patient mm); default: in the largest component of\n"
    "                 enamel (above --enamel), else the largest component above --iso\n"
    "  --enamel HU    enamel threshold for the default seed, default 2000 (enamel ~2500-3000 HU,\n"
    "                 dentin ~1700, cortical bone ~1000-1500)\n"
    "  --iso HU       surface iso-value, default 1000 (dentin/enamel above, ligament and pulp "
    "below;\n"
    "                 bone is kept apart by a 1500 HU core threshold)\n"
    "  --smooth N     Taubin smoothing iterations (default 0)\n"
    "  --keep-pulp    keep the pulp cavity as an inner surface (default: filled)\n"
    "  --faces N      decimate to N faces (default: keep all)\n"
    "  --opening R    opening radius in voxels against bridges to bone/neighbours (default 1)\n"
    "  --series UID   the SeriesInstanceUID to read when DIR holds several (see 'crownprep info "
    "DIR')\n"
    "  Prints a JSON summary: faces, vertices, volume_mm3, closed, seconds.";

int code_for(const geo::Error& e) {
    switch (e.code) {
        case geo::ErrorCode::Io:
        case geo::ErrorCode::InvalidInput:
        case geo::ErrorCode::NotFound:
        case geo::ErrorCode::Unsupported:
            return kExitBadInput;
        default:
            return kExitFailure;
    }
}

std::string json_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        o += c;
    }
    return o;
}

}  // namespace

int reconstruct_command(const Args& args) {
    auto parsed = parse_args(args,
                             {"--dicom", "--out", "--seed", "--iso", "--enamel", "--smooth",
                              "--faces", "--opening", "--series"},
                             {"--help", "--keep-pulp"});
    if (!parsed) return fail("reconstruct", parsed.error().message + "\n" + kUsage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    if (!parsed->get("--dicom") || !parsed->get("--out") || !parsed->positional.empty()) {
        std::fprintf(stderr, "%s\n", kUsage);
        return kExitUsage;
    }
    geo::SegmentationOptions opt;
    opt.fill_pulp = !parsed->has("--keep-pulp");
    if (auto s = parsed->get("--iso")) {
        char* end = nullptr;
        opt.iso_hu = std::strtod(s->c_str(), &end);
        if (end == s->c_str() || *end != '\0' || !std::isfinite(opt.iso_hu))
            return fail("reconstruct", "--iso: '" + *s + "' is not a number (HU)", kExitUsage);
    }
    if (auto s = parsed->get("--smooth")) {
        auto v = parse_count(*s, "--smooth");
        if (!v) return fail("reconstruct", v.error().message, kExitUsage);
        if (*v > 1000) return fail("reconstruct", "--smooth: at most 1000 iterations", kExitUsage);
        opt.smooth_iterations = int(*v);
    }
    if (auto s = parsed->get("--faces")) {
        auto v = parse_count(*s, "--faces");
        if (!v) return fail("reconstruct", v.error().message, kExitUsage);
        if (*v < 4) return fail("reconstruct", "--faces: give at least 4", kExitUsage);
        opt.target_faces = std::size_t(*v);
    }
    if (auto s = parsed->get("--opening")) {
        auto v = parse_count(*s, "--opening");
        if (!v) return fail("reconstruct", v.error().message, kExitUsage);
        if (*v > 8) return fail("reconstruct", "--opening: at most 8 voxels", kExitUsage);
        opt.opening_radius_vox = int(*v);
    }
    geo::AutoSeedOptions seed_options;
    seed_options.connectivity = opt.connectivity;
    if (auto s = parsed->get("--enamel")) {
        char* end = nullptr;
        seed_options.enamel_hu = std::strtod(s->c_str(), &end);
        if (end == s->c_str() || *end != '\0' || !std::isfinite(seed_options.enamel_hu))
            return fail("reconstruct", "--enamel: '" + *s + "' is not a number (HU)", kExitUsage);
    }
    std::optional<Eigen::Vector3d> seed;
    if (auto s = parsed->get("--seed")) {
        auto xyz = parse_xyz(*s, "--seed");
        if (!xyz) return fail("reconstruct", xyz.error().message, kExitUsage);
        seed = Eigen::Vector3d((*xyz)[0], (*xyz)[1], (*xyz)[2]);
    }

    const auto t0 = std::chrono::steady_clock::now();
    geo::Report report;
    // --dicom takes a series folder or a NRRD / NIfTI volume file.
    geo::Result<geo::Volume> volume = geo::make_error(geo::ErrorCode::Internal, "not read");
    if (auto uid = parsed->get("--series")) {
        // A folder with several series: the one the user names (info DIR lists them).
        geo::DicomReadOptions read_options;
        read_options.series_uid = *uid;
        volume = geo::read_dicom_series(*parsed->get("--dicom"), &report, read_options);
    } else {
        volume = geo::read_volume(*parsed->get("--dicom"), &report);
    }
    if (!volume) return fail("reconstruct", volume.error().message, code_for(volume.error()));
    bool auto_seed = false;
    const char* seed_from = "user";
    if (!seed) {
        auto s = geo::automatic_tooth_seed(*volume, opt.iso_hu, seed_options);
        if (!s) return fail("reconstruct", s.error().message, code_for(s.error()));
        seed = s->position_mm;
        auto_seed = true;
        seed_from = s->from_enamel ? "enamel" : "iso";
        if (s->from_enamel)
            std::fprintf(
                stderr,
                "crownprep reconstruct: no --seed given; seeded in the largest enamel component "
                "(>= %.0f HU, %.1f mm3) at %.2f,%.2f,%.2f mm\n",
                s->threshold_hu, s->component_mm3, seed->x(), seed->y(), seed->z());
        else
            std::fprintf(
                stderr,
                "crownprep reconstruct: warning: no enamel in the volume (no component of %.0f mm3 "
                ">= %.0f HU); seeded in the largest component above %.0f HU at %.2f,%.2f,%.2f mm, "
                "which may be bone: check the result or pass --seed X,Y,Z\n",
                seed_options.min_enamel_mm3, std::max(seed_options.enamel_hu, opt.iso_hu),
                opt.iso_hu, seed->x(), seed->y(), seed->z());
    }
    auto mesh = geo::segment_tooth(*volume, *seed, opt, {}, &report);
    if (!mesh) return fail("reconstruct", mesh.error().message, code_for(mesh.error()));
    if (auto w = geo::write_mesh(*parsed->get("--out"), *mesh); !w)
        return fail("reconstruct", w.error().message, code_for(w.error()));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& w : report.warnings)
        std::fprintf(stderr, "crownprep reconstruct: warning: %s\n", w.c_str());

    const geo::MeshInfo info = geo::analyze_mesh(*mesh);
    std::printf(
        "{\n  \"out\": \"%s\",\n  \"faces\": %zu,\n  \"vertices\": %zu,\n  \"volume_mm3\": %.3f,\n"
        "  \"closed\": %s,\n  \"iso_hu\": %.1f,\n  \"seed_mm\": [%.3f, %.3f, %.3f],\n"
        "  \"seed_auto\": %s,\n  \"seed_from\": \"%s\",\n  \"dims\": [%d, %d, %d],\n  "
        "\"warnings\": %zu,\n  \"seconds\": %.3f\n}\n",
        json_escape(*parsed->get("--out")).c_str(), info.faces, info.vertices,
        info.volume_mm3 ? *info.volume_mm3 : 0.0, info.closed ? "true" : "false", opt.iso_hu,
        seed->x(), seed->y(), seed->z(), auto_seed ? "true" : "false", seed_from, volume->dims[0],
        volume->dims[1], volume->dims[2], report.warnings.size(), seconds);
    return kExitOk;
}

}  // namespace crownprep::cli
