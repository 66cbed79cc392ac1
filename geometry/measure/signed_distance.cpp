#include "geometry/measure/signed_distance.h"

namespace crownprep::geo {

std::vector<float> signed_distances(const TriMesh& mesh, const Eigen::Isometry3d& to_target,
                                    const TriMesh& target, const TriangleBvh& target_bvh,
                                    double max_mm) {
    const MeshArrays t = to_arrays(target);
    std::vector<char> boundary(t.positions.size(), 0);
    for (auto v : target.vertices())
        if (target.is_boundary(v)) boundary[static_cast<std::size_t>(v.idx())] = 1;
    std::vector<float> out(mesh.n_vertices(), kNoDistance);
    for (auto v : mesh.vertices()) {
        const Eigen::Vector3d p = to_target * to_eigen(mesh.point(v));
        auto c = target_bvh.closest_point(p);
        if (!c || c->distance > max_mm || c->triangle >= t.triangles.size()) continue;
        const auto& f = t.triangles[c->triangle];
        if (boundary[f[0]] || boundary[f[1]] || boundary[f[2]]) continue;
        const Eigen::Vector3d n =
            (t.positions[f[1]] - t.positions[f[0]]).cross(t.positions[f[2]] - t.positions[f[0]]);
        const double sign = n.dot(p - c->point) >= 0 ? 1.0 : -1.0;
        out[static_cast<std::size_t>(v.idx())] = static_cast<float>(sign * c->distance);
    }
    return out;
}

}  // namespace crownprep::geo
