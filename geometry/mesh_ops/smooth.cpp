#include "geometry/mesh_ops/smooth.h"

#include <vector>

namespace crownprep::geo {

void taubin_smooth(TriMesh& mesh, int iterations, double lambda, double mu) {
    if (iterations <= 0 || mesh.n_vertices() == 0) return;
    // Flat CSR adjacency once; the loops below then touch only arrays.
    const std::size_t n = mesh.n_vertices();
    std::vector<std::uint32_t> start(n + 1, 0), nbr;
    std::vector<char> movable(n, 0);
    nbr.reserve(mesh.n_halfedges());
    for (std::size_t v = 0; v < n; ++v) {
        const auto vh = mesh.vertex_handle(static_cast<unsigned>(v));
        start[v] = std::uint32_t(nbr.size());
        if (mesh.status(vh).deleted()) continue;
        movable[v] = !mesh.is_boundary(vh) && !mesh.is_isolated(vh);
        for (auto vv : mesh.vv_range(vh)) nbr.push_back(std::uint32_t(vv.idx()));
    }
    start[n] = std::uint32_t(nbr.size());
    std::vector<Eigen::Vector3d> p(n), q(n);
    for (std::size_t v = 0; v < n; ++v) p[v] = to_eigen(mesh.point(mesh.vertex_handle(static_cast<unsigned>(v))));
    auto step = [&](double factor) {
        for (std::size_t v = 0; v < n; ++v) {
            const std::uint32_t b = start[v], e = start[v + 1];
            if (!movable[v] || b == e) {
                q[v] = p[v];
                continue;
            }
            Eigen::Vector3d s = Eigen::Vector3d::Zero();
            for (std::uint32_t k = b; k < e; ++k) s += p[nbr[k]];
            q[v] = p[v] + factor * (s / double(e - b) - p[v]);
        }
        p.swap(q);
    };
    for (int it = 0; it < iterations; ++it) {
        step(lambda);
        step(mu);
    }
    for (std::size_t v = 0; v < n; ++v) mesh.set_point(mesh.vertex_handle(static_cast<unsigned>(v)), to_point(p[v]));
    mesh.update_normals();
}

}  // namespace crownprep::geo
