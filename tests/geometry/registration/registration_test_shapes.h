#pragma once
// Procedural shapes for the registration and fusion tests: a bumpy sphere with no symmetry, caps.

#include <Eigen/Geometry>

#include <cmath>
#include <functional>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh.h"

namespace crownprep::testshapes {

using geo::TriMesh;

/// Icosphere of `radius_mm` with radial bumps r(n) = R (1 + 0.08 f(n)), f free of symmetries.
inline TriMesh bumpy_sphere(int level, double radius_mm = 5.0) {
    TriMesh m = fixtures::icosphere(level, 1.0);
    for (auto v : m.vertices()) {
        const Eigen::Vector3d n = geo::to_eigen(m.point(v)).normalized();
        const double f = std::sin(3.0 * n.x() + 1.0) * std::cos(2.0 * n.y() - 0.5) + 0.7 * n.z() * n.z() * n.x() +
                         0.4 * std::sin(5.0 * n.z() + 2.0 * n.y());
        m.set_point(v, geo::to_point(radius_mm * (1.0 + 0.08 * f) * n));
    }
    m.update_normals();
    return m;
}

/// Applies `T` to every vertex.
inline TriMesh transformed(const TriMesh& in, const Eigen::Isometry3d& T) {
    TriMesh m = in;
    for (auto v : m.vertices()) m.set_point(v, geo::to_point(T * geo::to_eigen(m.point(v))));
    m.update_normals();
    return m;
}

/// The faces of `in` whose three vertices pass `keep`, as a new mesh (unused vertices dropped).
inline TriMesh keep_faces(const TriMesh& in, const std::function<bool(const Eigen::Vector3d&)>& keep) {
    geo::MeshArrays a = geo::to_arrays(in), out;
    std::vector<int> remap(a.positions.size(), -1);
    for (const auto& t : a.triangles) {
        if (!(keep(a.positions[t[0]]) && keep(a.positions[t[1]]) && keep(a.positions[t[2]]))) continue;
        std::array<std::uint32_t, 3> nt{};
        for (int k = 0; k < 3; ++k) {
            int& r = remap[t[static_cast<std::size_t>(k)]];
            if (r < 0) { r = static_cast<int>(out.positions.size()); out.positions.push_back(a.positions[t[static_cast<std::size_t>(k)]]); }
            nt[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(r);
        }
        out.triangles.push_back(nt);
    }
    auto m = geo::build_trimesh(out);
    TriMesh r = std::move(*m);
    r.update_normals();
    return r;
}

/// 5 degrees about (1, 2, 3) through `centre`, then 1 mm along (0.6, -0.5, 0.62).
inline Eigen::Isometry3d peer_motion(const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = centre - T.linear() * centre + Eigen::Vector3d(0.6, -0.5, 0.62).normalized();
    return T;
}

inline double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    const Eigen::Matrix3d R = a.linear().transpose() * b.linear();
    const Eigen::Vector3d s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
    return std::atan2(0.5 * s.norm(), 0.5 * (R.trace() - 1.0)) * 180.0 / M_PI;
}

/// Translation error measured as the largest displacement difference over a ball of radius 10 mm
/// is overkill for tests: use the difference of translations at the origin.
inline double translation_error_mm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return (a.translation() - b.translation()).norm();
}

}  // namespace crownprep::testshapes
