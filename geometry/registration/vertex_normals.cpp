#include "geometry/registration/vertex_normals.h"

namespace crownprep::geo {

std::vector<Eigen::Vector3d> area_weighted_vertex_normals(
    const std::vector<Eigen::Vector3d>& positions, const std::vector<std::array<std::uint32_t, 3>>& triangles) {
    std::vector<Eigen::Vector3d> n(positions.size(), Eigen::Vector3d::Zero());
    for (const auto& t : triangles) {
        const Eigen::Vector3d c = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
        for (auto v : t) n[v] += c;
    }
    for (auto& v : n) {
        const double len = v.norm();
        v = len > 0.0 ? Eigen::Vector3d(v / len) : Eigen::Vector3d::Zero();
    }
    return n;
}

std::vector<Eigen::Vector3d> triangle_normals(const std::vector<Eigen::Vector3d>& positions,
                                              const std::vector<std::array<std::uint32_t, 3>>& triangles) {
    std::vector<Eigen::Vector3d> n;
    n.reserve(triangles.size());
    for (const auto& t : triangles) {
        const Eigen::Vector3d c = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
        const double len = c.norm();
        n.push_back(len > 0.0 ? Eigen::Vector3d(c / len) : Eigen::Vector3d::Zero());
    }
    return n;
}

MeshArrays handle_indexed_arrays(const TriMesh& mesh) {
    MeshArrays a;
    a.positions.resize(mesh.n_vertices());
    for (auto v : mesh.vertices()) a.positions[static_cast<std::size_t>(v.idx())] = to_eigen(mesh.point(v));
    a.triangles.reserve(mesh.n_faces());
    for (auto f : mesh.faces()) {  // the ranges skip deleted elements
        std::array<std::uint32_t, 3> t{};
        int k = 0;
        for (auto v : mesh.fv_range(f)) {
            if (k < 3) t[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(v.idx());
            ++k;
        }
        if (k == 3) a.triangles.push_back(t);
    }
    return a;
}

}  // namespace crownprep::geo
