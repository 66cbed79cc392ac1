#include "geometry/core/mesh_info.h"

#include <vector>

namespace crownprep::geo {

MeshInfo analyze_mesh(const TriMesh& mesh) {
    MeshInfo info;
    for (auto v : mesh.vertices()) {
        ++info.vertices;
        info.box.extend(to_eigen(mesh.point(v)));
        if (!mesh.is_isolated(v) && !mesh.is_manifold(v)) ++info.nonmanifold_vertices;
    }
    double edge_sum = 0.0;
    for (auto e : mesh.edges()) {
        ++info.edges;
        edge_sum += mesh.calc_edge_length(e);
        if (mesh.is_boundary(e)) ++info.boundary_edges;
    }
    info.mean_edge_mm = info.edges ? edge_sum / static_cast<double>(info.edges) : 0.0;

    double volume6 = 0.0;
    for (auto f : mesh.faces()) {
        ++info.faces;
        auto h = f.halfedge();
        const OpenMesh::Vec3d a = mesh.point(h.from()), b = mesh.point(h.to()),
                              c = mesh.point(h.next().to());
        const OpenMesh::Vec3d n = OpenMesh::cross(b - a, c - a);
        const double area2 = n.norm();
        info.area_mm2 += 0.5 * area2;
        volume6 += OpenMesh::dot(a, OpenMesh::cross(b, c));
        const double longest2 = std::max({(b - a).sqrnorm(), (c - b).sqrnorm(), (a - c).sqrnorm()});
        if (area2 <= 1e-12 * longest2 || longest2 == 0.0) ++info.degenerate_faces;
    }

    // Boundary loops: follow next_halfedge around each unvisited boundary halfedge.
    std::vector<char> seen(mesh.n_halfedges(), 0);
    for (auto h : mesh.halfedges()) {
        if (!h.is_boundary() || seen[static_cast<std::size_t>(h.idx())]) continue;
        ++info.boundary_loops;
        auto cur = h;
        // A loop cannot be longer than the number of halfedges; the bound guards a broken mesh.
        for (std::size_t steps = 0; steps <= mesh.n_halfedges(); ++steps) {
            seen[static_cast<std::size_t>(cur.idx())] = 1;
            cur = cur.next();
            if (cur == h || seen[static_cast<std::size_t>(cur.idx())]) break;
        }
    }

    // Components: flood fill over faces across shared edges.
    std::vector<char> done(mesh.n_faces(), 0);
    std::vector<TriMesh::FaceHandle> stack;
    for (auto f : mesh.faces()) {
        if (done[static_cast<std::size_t>(f.idx())]) continue;
        ++info.components;
        done[static_cast<std::size_t>(f.idx())] = 1;
        stack.assign(1, f);
        while (!stack.empty()) {
            auto g = stack.back();
            stack.pop_back();
            for (auto nb : mesh.ff_range(g)) {
                if (nb.deleted() || done[static_cast<std::size_t>(nb.idx())]) continue;
                done[static_cast<std::size_t>(nb.idx())] = 1;
                stack.push_back(nb);
            }
        }
    }

    info.closed = info.faces > 0 && info.boundary_edges == 0;
    if (info.closed) info.volume_mm3 = volume6 / 6.0;
    info.euler_characteristic = static_cast<int>(info.vertices) - static_cast<int>(info.edges) +
                                static_cast<int>(info.faces);
    return info;
}

}  // namespace crownprep::geo
