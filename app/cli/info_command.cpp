// `crownprep info FILE|DIR`: a JSON summary on stdout. A mesh file gives MeshInfo plus the
// file, format and import warnings; a folder gives the DICOM series summary (the series that
// would load, its geometry and HU range, and what was skipped and why).
// Adding a kind of input = one more branch in info_command() and one summarise_* function.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr const char* kUsage =
    "usage: crownprep info FILE|DIR\n"
    "\n"
    "Prints a JSON summary on stdout.\n"
    "  FILE  a mesh (.stl .ply .obj .off .gltf .glb; no extension: the format is sniffed):\n"
    "        counts, bounding box (mm), closedness, boundary loops, components, non-manifold\n"
    "        and degenerate counts, Euler characteristic, area (mm^2), volume (mm^3, when\n"
    "        closed), mean edge length (mm), and the repairs made while reading (warnings).\n"
    "  FILE  a volume (.nrrd .nhdr .nii .nii.gz): dims, spacing (mm), origin, orientation\n"
    "        (patient LPS), HU range, and any scaling or clamping applied.\n"
    "  DIR   a DICOM series folder: the series found, and for the one that loads (most slices,\n"
    "        or --series UID): dims, spacing (mm), origin, orientation, HU range, and the files\n"
    "        skipped and why. A series that cannot load is exit 2 with the reason.\n"
    "  --series UID   the SeriesInstanceUID to summarise (DIR only)\n"
    "\n"
    "Exit codes: 0 ok, 1 usage error, 2 bad input, 3 failure.";

ordered_json xyz(const Eigen::Vector3d& v) {
    return ordered_json::array({v.x(), v.y(), v.z()});
}

/// "FILE: reason" unless the reason already starts with the file name.
std::string with_file(const std::string& file, const std::string& reason) {
    return reason.rfind(file + ":", 0) == 0 ? reason : file + ": " + reason;
}

ordered_json mesh_json(const std::string& file, geo::MeshFormat format, const geo::MeshInfo& info,
                       const geo::Report& report) {
    ordered_json j;
    j["file"] = file;
    j["format"] = geo::to_string(format);
    j["vertices"] = info.vertices;
    j["faces"] = info.faces;
    j["edges"] = info.edges;
    j["bounding_box_mm"] = {
        {"min", xyz(info.box.min)}, {"max", xyz(info.box.max)}, {"size", xyz(info.box.size())}};
    j["closed"] = info.closed;
    j["boundary_edges"] = info.boundary_edges;
    j["boundary_loops"] = info.boundary_loops;
    j["components"] = info.components;
    j["nonmanifold_edges"] = info.nonmanifold_edges;
    j["nonmanifold_vertices"] = info.nonmanifold_vertices;
    j["degenerate_faces"] = info.degenerate_faces;
    j["euler_characteristic"] = info.euler_characteristic;
    j["area_mm2"] = info.area_mm2;
    j["volume_mm3"] = info.volume_mm3 ? ordered_json(*info.volume_mm3) : ordered_json(nullptr);
    j["mean_edge_mm"] = info.mean_edge_mm;
    j["warnings"] = report.warnings;
    return j;
}

int summarise_mesh(const std::string& file) {
    auto format = geo::mesh_format_for(file);
    if (!format) return fail("info", with_file(file, format.error().message), kExitBadInput);
    geo::Report report;
    // OpenMesh's "complex edge" per refused face is silenced (geometry/core/mesh.cpp): the
    // counts are in the report, and stderr stays one line on failure.
    auto mesh = geo::read_mesh(file, &report);
    if (!mesh) return fail("info", with_file(file, mesh.error().message), kExitBadInput);
    const geo::MeshInfo info = geo::analyze_mesh(*mesh);
    std::puts(mesh_json(file, *format, info, report).dump(2).c_str());
    return kExitOk;
}

void add_volume_fields(ordered_json& j, const geo::Volume& v) {
    j["dims"] = {v.dims[0], v.dims[1], v.dims[2]};
    j["spacing_mm"] = xyz(v.spacing_mm);
    j["origin_mm"] = xyz(v.origin_mm);
    j["direction"] = {xyz(v.direction.col(0)), xyz(v.direction.col(1)), xyz(v.direction.col(2))};
    const geo::BoundingBox box = v.grid().bounds();
    j["extent_mm"] = xyz(box.size());
    std::int16_t lo = INT16_MAX, hi = INT16_MIN;
    for (std::int16_t h : v.hu) {
        lo = std::min(lo, h);
        hi = std::max(hi, h);
    }
    j["hu_range"] = {lo, hi};
}

int summarise_volume_file(const std::string& file) {
    geo::Report report;
    auto volume = geo::read_volume_file(file, &report);
    if (!volume) return fail("info", with_file(file, volume.error().message), kExitBadInput);
    ordered_json j;
    j["file"] = file;
    const std::string name = fs::path(file).filename().string();
    j["format"] = name.find(".nii") != std::string::npos ? "nifti" : "nrrd";
    add_volume_fields(j, *volume);
    j["warnings"] = report.warnings;
    std::puts(j.dump(2).c_str());
    return kExitOk;
}

int summarise_folder(const std::string& dir, const std::string& series_uid) {
    geo::DicomReadOptions options;
    options.series_uid = series_uid;
    auto scan = geo::scan_dicom_folder(dir, options);
    if (!scan) return fail("info", with_file(dir, scan.error().message), kExitBadInput);
    geo::Report report;
    auto volume = geo::read_dicom_series(dir, &report, options);
    if (!volume) return fail("info", with_file(dir, volume.error().message), kExitBadInput);

    ordered_json j;
    std::error_code ec;
    j[fs::is_directory(dir, ec) ? "folder" : "file"] = dir;
    j["format"] = "dicom";
    ordered_json series = ordered_json::array();
    for (const auto& s : scan->series)
        series.push_back({{"uid", s.series_uid},
                          {"modality", s.modality},
                          {"description", s.description},
                          {"files", s.num_files},
                          {"frames", s.num_frames},
                          {"rows", s.rows},
                          {"columns", s.columns}});
    j["series"] = series;
    add_volume_fields(j, *volume);
    ordered_json skipped = ordered_json::array();
    for (const auto& p : scan->not_dicom)
        skipped.push_back({{"file", p.string()}, {"why", "not a DICOM file"}});
    for (const auto& p : scan->not_image)
        skipped.push_back({{"file", p.string()}, {"why", "DICOM without image pixels"}});
    j["skipped"] = skipped;
    j["warnings"] = report.warnings;
    std::puts(j.dump(2).c_str());
    return kExitOk;
}

}  // namespace

int info_command(const Args& args) {
    auto parsed = parse_args(args, {"--series"}, {"--help"});
    if (!parsed)
        return fail("info", parsed.error().message + " (try 'crownprep info --help')", kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    if (parsed->positional.size() != 1)
        return fail("info", "expected exactly one FILE or DIR (try 'crownprep info --help')",
                    kExitUsage);
    const std::string& target = parsed->positional[0];
    std::error_code ec;
    if (fs::is_directory(target, ec))
        return summarise_folder(target, parsed->get("--series").value_or(""));
    if (geo::is_volume_file(target)) return summarise_volume_file(target);
    // A DICOM file by its content (any name): summarised like a folder holding just it; a DICOMDIR
    // stands for its folder.
    if (fs::is_regular_file(target, ec) && geo::looks_like_dicom(target)) {
        if (fs::path(target).filename() == "DICOMDIR")
            return summarise_folder(fs::path(target).parent_path().string(),
                                    parsed->get("--series").value_or(""));
        return summarise_folder(target, parsed->get("--series").value_or(""));
    }
    if (parsed->has("--series"))
        return fail("info", "--series applies to a DICOM folder, not to a file", kExitUsage);
    if (!fs::exists(target, ec)) return fail("info", target + ": no such file", kExitBadInput);
    // An extension that is not a mesh's: neither a mesh, a volume nor (by content) DICOM. A file
    // without an extension goes to the mesh reader, which sniffs it.
    const std::string ext = fs::path(target).extension().string();
    if (!ext.empty() && !geo::mesh_format_for(target))
        return fail("info",
                    target +
                        ": not a mesh (.stl .ply .obj .off .gltf .glb), a volume (.nrrd .nhdr .nii "
                        ".nii.gz) or a DICOM file" +
                        unreadable_hint(target),
                    kExitBadInput);
    return summarise_mesh(target);
}

}  // namespace crownprep::cli
