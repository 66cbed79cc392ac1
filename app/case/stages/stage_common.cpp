#include "app/case/stages/stage_common.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::app::stages {

json points_json(const std::vector<Eigen::Vector3d>& pts) {
    json a = json::array();
    for (const auto& p : pts) a.push_back(point_json(p));
    return a;
}

json matrix_json(const Eigen::Matrix4d& m) {
    json a = json::array();
    for (int r = 0; r < 4; ++r) a.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    return a;
}

geo::Result<Eigen::Vector3d> point_from_json(const json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 3)
        return geo::make_error(geo::ErrorCode::InvalidInput, what + ": expected [x, y, z] (mm)");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
        if (!j[k].is_number() || !std::isfinite(j[k].get<double>()) ||
            std::abs(j[k].get<double>()) > 1e5)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   what + ": coordinates must be finite numbers (mm)");
        p[k] = j[k].get<double>();
    }
    return p;
}

geo::Result<std::vector<Eigen::Vector3d>> points_from_json(const json& j, const std::string& what) {
    if (!j.is_array())
        return geo::make_error(geo::ErrorCode::InvalidInput, what + ": expected a list of points");
    if (j.size() > 10'000'000)
        return geo::make_error(geo::ErrorCode::InvalidInput, what + ": more than 10^7 points");
    std::vector<Eigen::Vector3d> out;
    out.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
        auto p = point_from_json(j[i], what + "[" + std::to_string(i) + "]");
        if (!p) return p.error();
        out.push_back(*p);
    }
    return out;
}

geo::Result<Eigen::Isometry3d> isometry_from_json(const json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 4)
        return geo::make_error(geo::ErrorCode::InvalidInput, what + ": must be a list of 4 rows");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
        const json& row = j[static_cast<std::size_t>(r)];
        if (!row.is_array() || row.size() != 4)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   what + ": row " + std::to_string(r + 1) + " must hold 4 numbers");
        for (int c = 0; c < 4; ++c) {
            const json& v = row[static_cast<std::size_t>(c)];
            if (!v.is_number() || !std::isfinite(v.get<double>()))
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       what + ": entry (" + std::to_string(r + 1) + ", " +
                                           std::to_string(c + 1) + ") is not a finite number");
            M(r, c) = v.get<double>();
        }
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9 ||
        (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        R.determinant() < 0.0)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               what + ": not a rigid motion (rotation + translation)");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
}

geo::Result<json> read_json_file(const fs::path& file) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
        return geo::make_error(geo::ErrorCode::Io, "cannot open '" + file.string() + "': no such file");
    if (fs::file_size(file, ec) > (256u << 20))
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "'" + file.string() + "' is over 256 MiB: not a crownprep JSON file");
    std::ifstream in(file, std::ios::binary);
    if (!in) return geo::make_error(geo::ErrorCode::Io, "cannot read '" + file.string() + "'");
    json j = json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded())
        return geo::make_error(geo::ErrorCode::InvalidInput, file.string() + ": not valid JSON");
    return j;
}

geo::Result<void> write_json_file(const fs::path& file, const json& j) {
    return geo::write_text_atomically(file, j.dump(1) + "\n");
}

namespace {

/// The exact (float64) copy of a mesh result, which reopening reads: STL is float32.
fs::path exact_copy(const fs::path& dir, const std::string& name) {
    return dir / "exact" / fs::path(name).replace_extension(".ply");
}

}  // namespace

geo::Result<std::vector<Eigen::Vector3d>> read_margin_file(const fs::path& file) {
    auto j = read_json_file(file);
    if (!j) return j.error();
    const std::string name = file.filename().string();
    if (!j->is_object()) return geo::make_error(geo::ErrorCode::InvalidInput, name + ": not a JSON object");
    auto pts = points_from_json(j->value("points", json()), name + ": points");
    if (!pts) return pts.error();
    if (pts->size() < 3)
        return geo::make_error(geo::ErrorCode::InvalidInput, name + ": fewer than 3 margin points");
    return pts;
}

geo::Result<geo::Axis> read_axis_file(const fs::path& file) {
    auto j = read_json_file(file);
    if (!j) return j.error();
    const std::string name = file.filename().string();
    if (!j->is_object()) return geo::make_error(geo::ErrorCode::InvalidInput, name + ": not a JSON object");
    auto o = point_from_json(j->value("origin", json()), name + ": origin");
    if (!o) return o.error();
    auto d = point_from_json(j->value("direction", json()), name + ": direction");
    if (!d) return d.error();
    if (!(d->norm() > 1e-9))
        return geo::make_error(geo::ErrorCode::InvalidInput, name + ": direction is zero");
    return geo::Axis{*o, d->normalized()};
}

geo::Result<Eigen::Isometry3d> read_transform_file(const fs::path& file) {
    auto j = read_json_file(file);
    if (!j) return j.error();
    // json::value() throws on anything but an object: check first (a list is a common mistake).
    if (!j->is_object())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               file.string() + ": not a JSON object with a \"matrix\"");
    return isometry_from_json(j->value("matrix", json()), file.string() + ": \"matrix\"");
}

geo::Result<void> write_mesh_result(const fs::path& dir, const std::string& name,
                                    const geo::TriMesh& mesh, std::vector<std::string>& files) {
    if (auto w = geo::write_mesh(dir / name, mesh); !w) return w;
    std::error_code ec;
    fs::create_directories(dir / "exact", ec);
    geo::MeshWriteOptions exact;
    exact.double_precision = true;
    if (auto w = geo::write_mesh(exact_copy(dir, name), mesh, exact); !w) return w;
    files.push_back(name);
    return {};
}

geo::Result<MeshPtr> read_mesh_result(const fs::path& dir, const std::string& name) {
    std::error_code ec;
    const fs::path exact = exact_copy(dir, name);
    auto m = geo::read_mesh(fs::exists(exact, ec) ? exact : dir / name);
    if (!m) return m.error();
    return MeshPtr(std::make_shared<geo::TriMesh>(std::move(*m)));
}

}  // namespace crownprep::app::stages
