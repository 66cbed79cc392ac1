// crownprep fuse: Laplacian fusion of a registered CT tooth with the scan crown.

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "geometry/deform/fuse_ct_with_scan.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::cli {

namespace {

const char* kUsage =
    "usage: crownprep fuse --ct CT.stl --scan SCANCROWN.stl --transform T.json --out FUSED.stl\n"
    "  Maps CT into the scan frame with T.json's \"matrix\" (from `crownprep register`), then deforms\n"
    "  its crown onto the scan crown by Laplacian fusion; the roots stay the CT's. FUSED.stl is in\n"
    "  the scan frame. Prints a JSON summary (counts, crown distances to the scan, folds).";

int exit_code_for(geo::ErrorCode c) {
    return c == geo::ErrorCode::Io || c == geo::ErrorCode::InvalidInput || c == geo::ErrorCode::Unsupported
               ? kExitBadInput
               : kExitFailure;
}

geo::Result<Eigen::Isometry3d> read_transform(const std::string& path) {
    std::ifstream in(path);
    if (!in) return geo::make_error(geo::ErrorCode::Io, "cannot open '" + path + "'");
    nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return geo::make_error(geo::ErrorCode::InvalidInput, path + ": not valid JSON");
    const auto it = j.find("matrix");
    if (it == j.end() || !it->is_array() || it->size() != 4)
        return geo::make_error(geo::ErrorCode::InvalidInput, path + ": \"matrix\" must be a list of 4 rows");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
        const auto& row = (*it)[static_cast<std::size_t>(r)];
        if (!row.is_array() || row.size() != 4)
            return geo::make_error(geo::ErrorCode::InvalidInput, path + ": matrix row " + std::to_string(r + 1) + " must hold 4 numbers");
        for (int c = 0; c < 4; ++c) {
            const auto& v = row[static_cast<std::size_t>(c)];
            if (!v.is_number() || !std::isfinite(v.get<double>()))
                return geo::make_error(geo::ErrorCode::InvalidInput, path + ": matrix entry (" + std::to_string(r + 1) + ", " +
                                                                        std::to_string(c + 1) + ") is not a finite number");
            M(r, c) = v.get<double>();
        }
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9 ||
        (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0.0)
        return geo::make_error(geo::ErrorCode::InvalidInput, path + ": matrix is not a rigid motion (rotation + translation)");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
}

}  // namespace

int fuse_command(const Args& args) {
    auto parsed = parse_args(args, {"--ct", "--scan", "--transform", "--out"}, {"--help"});
    if (!parsed) return fail("fuse", parsed.error().message + "\n" + kUsage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(kUsage);
        return kExitOk;
    }
    for (const char* req : {"--ct", "--scan", "--transform", "--out"})
        if (!parsed->get(req)) return fail("fuse", std::string("missing ") + req + "\n" + kUsage, kExitUsage);
    if (!parsed->positional.empty())
        return fail("fuse", "unexpected argument '" + parsed->positional.front() + "'\n" + kUsage, kExitUsage);

    auto T = read_transform(*parsed->get("--transform"));
    if (!T) return fail("fuse", T.error().message, exit_code_for(T.error().code));
    auto ct = geo::read_mesh(*parsed->get("--ct"));
    if (!ct) return fail("fuse", ct.error().message, exit_code_for(ct.error().code));
    auto scan = geo::read_mesh(*parsed->get("--scan"));
    if (!scan) return fail("fuse", scan.error().message, exit_code_for(scan.error().code));
    for (auto v : ct->vertices()) ct->set_point(v, geo::to_point(*T * geo::to_eigen(ct->point(v))));
    ct->update_normals();

    auto r = geo::fuse_ct_with_scan(*ct, *scan);
    if (!r) return fail("fuse", r.error().message, exit_code_for(r.error().code));
    if (auto w = geo::write_mesh(*parsed->get("--out"), r->mesh); !w)
        return fail("fuse", w.error().message, kExitBadInput);
    nlohmann::json j;
    j["out"] = *parsed->get("--out");
    j["constrained"] = r->constrained;
    j["anchored"] = r->anchored;
    j["free"] = r->free;
    j["crown_mean_distance_mm"] = r->crown_mean_distance_mm;
    j["crown_max_distance_mm"] = r->crown_max_distance_mm;
    j["max_displacement_mm"] = r->max_displacement_mm;
    j["flipped_faces"] = r->flipped_faces;
    j["iterations"] = r->iterations;
    j["warnings"] = r->report.warnings;
    std::puts(j.dump(2).c_str());
    return kExitOk;
}

}  // namespace crownprep::cli
