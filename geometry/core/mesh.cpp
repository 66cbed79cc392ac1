#include "geometry/core/mesh.h"

#include <OpenMesh/Core/System/omstream.hh>

#include <cmath>
#include <string>

namespace crownprep::geo {

namespace {
// OpenMesh's error stream, silenced once for the process before main() runs: build_trimesh counts
// and reports the faces OpenMesh refuses (its own line per face would flood stderr), and the
// library makes that stream lazily without a lock, so two threads building meshes at once (the
// study reads its real crowns in parallel) crashed creating it. Never re-enabled: toggling it
// per call from several threads was a data race too.
const bool kOpenMeshErrorsSilenced = [] {
    omerr().disable();
    return true;
}();
}  // namespace

Result<TriMesh> build_trimesh(const MeshArrays& soup, Report* report, MeshBuildStats* stats) {
    TriMesh mesh;
    const std::size_t nv = soup.positions.size();
    mesh.reserve(nv, soup.triangles.size() * 3 / 2, soup.triangles.size());
    for (std::size_t i = 0; i < nv; ++i) {
        const Eigen::Vector3d& p = soup.positions[i];
        if (!p.allFinite())
            return Error{ErrorCode::InvalidInput, "vertex " + std::to_string(i) +
                                                      " has a non-finite coordinate (NaN or Inf)"};
        mesh.add_vertex(to_point(p));
    }
    MeshBuildStats local;
    std::vector<TriMesh::VertexHandle> face(3);
    // The refusals are counted and reported below (OpenMesh's stream is silenced, see above).
    (void)kOpenMeshErrorsSilenced;
    for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
        const auto& t = soup.triangles[f];
        for (int k = 0; k < 3; ++k) {
            if (t[k] >= nv)
                return Error{ErrorCode::InvalidInput,
                             "face " + std::to_string(f) + " refers to vertex " +
                                 std::to_string(t[k]) + " but there are only " +
                                 std::to_string(nv) + " vertices"};
            face[k] = TriMesh::VertexHandle(static_cast<int>(t[k]));
        }
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            ++local.degenerate_faces_dropped;
            continue;
        }
        // OpenMesh refuses complex edges/vertices with an invalid handle and no other word.
        if (!mesh.add_face(face).is_valid()) ++local.nonmanifold_faces_dropped;
    }
    if (report) {
        if (local.degenerate_faces_dropped)
            report->warn(std::to_string(local.degenerate_faces_dropped) +
                         " degenerate faces (a repeated vertex) dropped");
        if (local.nonmanifold_faces_dropped)
            report->warn(std::to_string(local.nonmanifold_faces_dropped) +
                         " faces dropped because they would make a non-manifold edge or vertex");
    }
    if (stats) *stats = local;
    mesh.update_normals();
    return mesh;
}

void append(MeshArrays& to, const MeshArrays& from) {
    const auto base = static_cast<std::uint32_t>(to.positions.size());
    to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
    to.triangles.reserve(to.triangles.size() + from.triangles.size());
    for (const auto& t : from.triangles)
        to.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

MeshArrays to_arrays(const TriMesh& mesh) {
    MeshArrays out;
    std::vector<std::uint32_t> remap(mesh.n_vertices(), UINT32_MAX);
    out.positions.reserve(mesh.n_vertices());
    for (auto v : mesh.vertices()) {
        remap[v.idx()] = static_cast<std::uint32_t>(out.positions.size());
        out.positions.push_back(to_eigen(mesh.point(v)));
    }
    out.triangles.reserve(mesh.n_faces());
    for (auto f : mesh.faces()) {
        std::array<std::uint32_t, 3> t{};
        int k = 0;
        for (auto v : f.vertices()) {
            if (k < 3) t[k] = remap[v.idx()];
            ++k;
        }
        out.triangles.push_back(t);
    }
    return out;
}

BoundingBox bounding_box(const TriMesh& mesh) {
    BoundingBox box;
    for (auto v : mesh.vertices()) box.extend(to_eigen(mesh.point(v)));
    return box;
}

}  // namespace crownprep::geo
