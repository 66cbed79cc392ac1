#include "geometry/mesh_ops/components.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace crownprep::geo {

double signed_volume(const TriMesh& mesh) {
    double v = 0.0;
    for (auto f : mesh.faces()) {
        if (mesh.status(f).deleted()) continue;
        auto it = mesh.cfv_iter(f);
        const Eigen::Vector3d a = to_eigen(mesh.point(*it++));
        const Eigen::Vector3d b = to_eigen(mesh.point(*it++));
        const Eigen::Vector3d c = to_eigen(mesh.point(*it));
        v += a.dot(b.cross(c));
    }
    return v / 6.0;
}

namespace {

double area_of(const TriMesh& mesh) {
    double a = 0.0;
    for (auto f : mesh.faces()) {
        auto it = mesh.cfv_iter(f);
        const Eigen::Vector3d p = to_eigen(mesh.point(*it++));
        const Eigen::Vector3d q = to_eigen(mesh.point(*it++));
        const Eigen::Vector3d r = to_eigen(mesh.point(*it));
        a += 0.5 * (q - p).cross(r - p).norm();
    }
    return a;
}

}  // namespace

std::vector<TriMesh> split_components(const TriMesh& mesh) {
    const int nf = static_cast<int>(mesh.n_faces());
    std::vector<int> label(static_cast<std::size_t>(nf), -1);
    int count = 0;
    std::vector<int> stack;
    for (int f0 = 0; f0 < nf; ++f0) {
        const auto fh0 = mesh.face_handle(f0);
        if (label[f0] >= 0 || mesh.status(fh0).deleted()) continue;
        label[f0] = count;
        stack.assign(1, f0);
        while (!stack.empty()) {
            const auto fh = mesh.face_handle(stack.back());
            stack.pop_back();
            for (auto g : mesh.ff_range(fh)) {
                if (mesh.status(g).deleted() || label[g.idx()] >= 0) continue;
                label[g.idx()] = count;
                stack.push_back(g.idx());
            }
        }
        ++count;
    }
    std::vector<MeshArrays> parts(static_cast<std::size_t>(count));
    std::vector<std::uint32_t> remap(mesh.n_vertices(), UINT32_MAX);
    std::vector<int> remap_owner(mesh.n_vertices(), -1);
    for (int f = 0; f < nf; ++f) {
        if (label[f] < 0) continue;
        MeshArrays& part = parts[static_cast<std::size_t>(label[f])];
        std::array<std::uint32_t, 3> tri{};
        int k = 0;
        for (auto v : mesh.fv_range(mesh.face_handle(f))) {
            const auto vi = static_cast<std::size_t>(v.idx());
            if (remap_owner[vi] != label[f]) {
                remap_owner[vi] = label[f];
                remap[vi] = static_cast<std::uint32_t>(part.positions.size());
                part.positions.push_back(to_eigen(mesh.point(v)));
            }
            tri[static_cast<std::size_t>(k++)] = remap[vi];
        }
        part.triangles.push_back(tri);
    }
    std::vector<TriMesh> out;
    for (const auto& part : parts) {
        auto m = build_trimesh(part);
        if (m) out.push_back(std::move(*m));
    }
    std::vector<double> key(out.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double v = std::abs(signed_volume(out[i]));
        key[i] = v > 0 ? v : 1e-12 * area_of(out[i]);
    }
    std::vector<std::size_t> order(out.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return key[a] > key[b]; });
    std::vector<TriMesh> sorted;
    sorted.reserve(out.size());
    for (auto i : order) sorted.push_back(std::move(out[i]));
    return sorted;
}

TriMesh flipped(const TriMesh& mesh) {
    MeshArrays a = to_arrays(mesh);
    for (auto& t : a.triangles) std::swap(t[1], t[2]);
    auto m = build_trimesh(a);
    return m ? std::move(*m) : TriMesh{};
}

}  // namespace crownprep::geo
