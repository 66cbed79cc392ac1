#include "geometry/evaluate/prepared_region.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace crownprep::geo {

double estimate_noise_sigma(const std::vector<double>& d) {
    std::vector<double> near;
    for (double x : d)
        if (x < 0.1) near.push_back(x);
    if (near.empty()) return 0.0;
    auto mid = near.begin() + static_cast<std::ptrdiff_t>(near.size() / 2);
    std::nth_element(near.begin(), mid, near.end());
    return *mid / 0.6745;
}

double estimate_unchanged_tolerance(const std::vector<double>& d) {
    return std::clamp(5.0 * estimate_noise_sigma(d), 0.01, 0.1);
}

Result<PreparedRegion> find_prepared_region(const TriMesh& after, std::vector<double> signed_mm,
                                            double tol) {
    if (signed_mm.size() != after.n_vertices())
        return make_error(ErrorCode::InvalidInput,
                          "prepared region: " + std::to_string(signed_mm.size()) +
                              " distances for " + std::to_string(after.n_vertices()) + " vertices");
    PreparedRegion r;
    r.signed_distance_mm = std::move(signed_mm);
    r.distance_mm.resize(r.signed_distance_mm.size());
    for (std::size_t i = 0; i < r.distance_mm.size(); ++i)
        r.distance_mm[i] = std::abs(r.signed_distance_mm[i]);
    r.noise_sigma_mm = estimate_noise_sigma(r.distance_mm);
    r.tolerance_mm = tol > 0.0 ? tol : std::clamp(5.0 * r.noise_sigma_mm, 0.01, 0.1);
    const std::size_t nv = after.n_vertices(), nf = after.n_faces();
    r.changed.assign(nv, 0);
    for (std::size_t i = 0; i < nv; ++i) r.changed[i] = r.distance_mm[i] > r.tolerance_mm;

    // Faces with a changed corner, grouped into edge-connected components.
    std::vector<char> changed_face(nf, 0);
    std::vector<double> area(nf, 0.0);
    double total_area = 0.0, changed_area = 0.0, outside_area = 0.0;
    for (auto f : after.faces()) {
        int k = 0;
        Eigen::Vector3d p[3];
        bool any = false, outside = true;
        for (auto v : after.fv_range(f)) {
            p[k++] = to_eigen(after.point(v));
            any = any || r.changed[v.idx()];
            outside = outside && r.signed_distance_mm[v.idx()] > r.tolerance_mm;
        }
        area[f.idx()] = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
        total_area += area[f.idx()];
        changed_face[f.idx()] = any;
        if (!any) r.unchanged_area_mm2 += area[f.idx()];
        if (any) changed_area += area[f.idx()];
        if (outside) outside_area += area[f.idx()];
    }
    std::vector<int> comp(nf, -1);
    std::vector<double> comp_area;
    std::vector<int> stack;
    for (std::size_t f0 = 0; f0 < nf; ++f0) {
        if (!changed_face[f0] || comp[f0] >= 0) continue;
        const int id = static_cast<int>(comp_area.size());
        comp_area.push_back(0.0);
        stack.assign(1, static_cast<int>(f0));
        comp[f0] = id;
        while (!stack.empty()) {
            const int f = stack.back();
            stack.pop_back();
            comp_area[id] += area[f];
            for (auto g : after.ff_range(after.face_handle(f)))
                if (changed_face[g.idx()] && comp[g.idx()] < 0) {
                    comp[g.idx()] = id;
                    stack.push_back(g.idx());
                }
        }
    }
    if (comp_area.empty())
        return make_error(ErrorCode::InvalidInput,
                          "evaluate: the prepared mesh equals the original within " +
                              std::to_string(r.tolerance_mm) +
                              " mm: nothing was prepared (check that --after is the preparation)");
    if (r.unchanged_area_mm2 < 0.01 * total_area)
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: the prepared mesh shares no surface with the original (" +
                std::to_string(100.0 * r.unchanged_area_mm2 / std::max(total_area, 1e-300)) +
                " % of it within " + std::to_string(r.tolerance_mm) +
                " mm): the evaluation needs the untouched root of the same tooth in the same "
                "frame; "
                "check that the two meshes belong together and are registered");
    // A preparation removes material: a changed surface standing largely outside the original is
    // another tooth, or the same one out of register (a scan's slight over-contour stays far
    // below).
    if (outside_area > 0.2 * changed_area)
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: " + std::to_string(std::lround(100.0 * outside_area / changed_area)) +
                " % of the changed surface lies outside the original: a preparation only "
                "removes material; check that the two meshes belong together and are "
                "registered");
    const int best =
        static_cast<int>(std::max_element(comp_area.begin(), comp_area.end()) - comp_area.begin());
    r.prepared_face.assign(nf, 0);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (std::size_t f = 0; f < nf; ++f)
        if (comp[f] == best) {
            r.prepared_face[f] = 1;
            r.prepared_area_mm2 += area[f];
            Eigen::Vector3d c = Eigen::Vector3d::Zero();
            for (auto v : after.fv_range(after.face_handle(static_cast<int>(f))))
                c += to_eigen(after.point(v));
            centroid += area[f] * c / 3.0;
        }
    r.prepared_centroid = centroid / std::max(r.prepared_area_mm2, 1e-300);

    // Border walk: a halfedge of a prepared face whose opposite face is not prepared. From its end
    // vertex, turn through the prepared faces around it to the next border halfedge.
    auto in_region = [&](OpenMesh::HalfedgeHandle h) {
        const auto f = after.face_handle(h);
        return f.is_valid() && r.prepared_face[f.idx()];
    };
    std::vector<char> visited(after.n_halfedges(), 0);
    std::vector<std::pair<double, std::vector<int>>> loops;
    for (auto h0 : after.halfedges()) {
        if (visited[h0.idx()] || !in_region(h0) || in_region(after.opposite_halfedge_handle(h0)))
            continue;
        std::vector<int> loop;
        double len = 0.0;
        auto h = h0;
        const std::size_t guard = after.n_halfedges();
        for (std::size_t step = 0; step <= guard; ++step) {
            visited[h.idx()] = 1;
            loop.push_back(after.from_vertex_handle(h).idx());
            len += (to_eigen(after.point(after.to_vertex_handle(h))) -
                    to_eigen(after.point(after.from_vertex_handle(h))))
                       .norm();
            auto n = after.next_halfedge_handle(h);
            std::size_t spins = 0;
            while (in_region(after.opposite_halfedge_handle(n)) && spins++ < guard)
                n = after.next_halfedge_handle(after.opposite_halfedge_handle(n));
            h = n;
            if (h == h0 || visited[h.idx()]) break;
        }
        loops.push_back({len, std::move(loop)});
    }
    if (loops.empty())
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: the prepared region has no border with the untouched surface (no margin)");
    std::sort(loops.begin(), loops.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    for (auto& [len, loop] : loops) {
        r.border_lengths_mm.push_back(len);
        r.border_loops.push_back(std::move(loop));
    }
    return r;
}

}  // namespace crownprep::geo
