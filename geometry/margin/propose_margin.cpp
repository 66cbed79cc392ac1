#include "geometry/margin/propose_margin.h"

#include <algorithm>
#include <unordered_map>

#include "geometry/margin/polyline_on_surface.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

Result<std::vector<Eigen::Vector3d>> propose_margin(const TriMesh& scan, const Eigen::Vector3d& hint,
                                                    const MarginOptions& options) {
    auto tracer = MarginTracer::create(scan, options);
    if (!tracer) return tracer.error();
    return propose_margin(*tracer, to_arrays(scan), hint);
}

Result<std::vector<Eigen::Vector3d>> propose_margin(MarginTracer& tracer, const MeshArrays& m,
                                                    const Eigen::Vector3d& hint) {
    const MarginOptions& opt = tracer.options();
    auto seed = tracer.nearest_vertex(hint);
    if (!seed) return make_error(seed.error().code, "propose margin: the hint: " + seed.error().message);
    const std::size_t nv = m.num_vertices();
    if (static_cast<std::size_t>(tracer.k_min().size()) != nv)
        return make_error(ErrorCode::InvalidInput, "propose margin: the tracer was built for another mesh");
    std::vector<std::vector<int>> nbr(nv);
    for (const auto& f : m.triangles)
        for (int k = 0; k < 3; ++k) nbr[f[k]].push_back(static_cast<int>(f[(k + 1) % 3]));
    for (const auto& f : m.triangles)
        for (int k = 0; k < 3; ++k) nbr[f[(k + 1) % 3]].push_back(static_cast<int>(f[k]));
    const double thr = -opt.proposal_concavity * tracer.curvature_reference();
    const Eigen::Vector3d c0 = m.positions[static_cast<std::size_t>(*seed)];
    const double r2 = opt.proposal_max_radius_mm * opt.proposal_max_radius_mm;
    std::vector<char> in(nv, 0);
    std::vector<int> stack{*seed};
    in[static_cast<std::size_t>(*seed)] = 1;
    while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        for (int w : nbr[static_cast<std::size_t>(v)]) {
            const auto sw = static_cast<std::size_t>(w);
            if (in[sw] || tracer.k_min()[w] < thr || (m.positions[sw] - c0).squaredNorm() > r2) continue;
            in[sw] = 1;
            stack.push_back(w);
        }
    }
    // Fill holes: every component of the complement except the largest joins the region.
    {
        std::vector<int> comp(nv, -1);
        std::vector<std::size_t> size;
        for (std::size_t s = 0; s < nv; ++s) {
            if (in[s] || comp[s] >= 0) continue;
            const int id = static_cast<int>(size.size());
            size.push_back(0);
            comp[s] = id;
            stack.assign(1, static_cast<int>(s));
            while (!stack.empty()) {
                const int v = stack.back();
                stack.pop_back();
                ++size.back();
                for (int w : nbr[static_cast<std::size_t>(v)])
                    if (!in[static_cast<std::size_t>(w)] && comp[static_cast<std::size_t>(w)] < 0) {
                        comp[static_cast<std::size_t>(w)] = id;
                        stack.push_back(w);
                    }
            }
        }
        if (size.empty())
            return make_error(ErrorCode::NotFound,
                              "propose margin: the region grown from the hint covers the whole mesh (no concave "
                              "crease found); lower proposal_concavity or place the picks by hand");
        const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
        for (std::size_t v = 0; v < nv; ++v)
            if (!in[v] && comp[v] != largest) in[v] = 1;
    }
    // Boundary halfedges of the region's faces, chained into loops.
    std::unordered_map<std::uint64_t, int> face_edges;  // directed edge a->b of a region face
    auto key = [](std::uint64_t a, std::uint64_t b) { return a << 32 | b; };
    for (const auto& f : m.triangles)
        if (in[f[0]] && in[f[1]] && in[f[2]])
            for (int k = 0; k < 3; ++k) face_edges[key(f[k], f[(k + 1) % 3])] = 1;
    std::unordered_map<std::uint32_t, std::uint32_t> next;
    for (const auto& [e, one] : face_edges) {
        (void)one;
        const auto a = static_cast<std::uint32_t>(e >> 32), b = static_cast<std::uint32_t>(e & 0xffffffffu);
        if (!face_edges.count(key(b, a))) next[a] = b;
    }
    std::vector<Eigen::Vector3d> best;
    std::unordered_map<std::uint32_t, char> used;
    for (const auto& [start, nb] : next) {
        (void)nb;
        if (used.count(start)) continue;
        std::vector<Eigen::Vector3d> loop;
        std::uint32_t v = start;
        while (!used.count(v)) {
            used[v] = 1;
            loop.push_back(m.positions[v]);
            auto it = next.find(v);
            if (it == next.end()) break;
            v = it->second;
        }
        if (closed_polyline_length(loop) > closed_polyline_length(best)) best = std::move(loop);
    }
    if (best.size() < 3)
        return make_error(ErrorCode::NotFound, "propose margin: no closed boundary around the hint");
    // Picks along the boundary, traced with the heuristic search (pulls the loop into the crease).
    const int np = std::max(3, opt.proposal_picks);
    std::vector<Eigen::Vector3d> picks = resample_closed(best, closed_polyline_length(best) / np);
    // The region stops short of the crease: move each pick to the most concave vertex within
    // kProposalSnapMm (outside the region) before tracing.
    constexpr double kProposalSnapMm = 1.0;
    for (auto& p : picks) {
        auto v0 = tracer.nearest_vertex(p);
        if (!v0) continue;
        const Eigen::Vector3d c = m.positions[static_cast<std::size_t>(*v0)];
        int bestv = *v0;
        double bestk = tracer.k_min()[*v0];
        std::vector<int> st{*v0};
        std::unordered_map<int, char> seen{{*v0, 1}};
        while (!st.empty()) {
            const int v = st.back();
            st.pop_back();
            if (tracer.k_min()[v] < bestk) bestk = tracer.k_min()[v], bestv = v;
            for (int w : nbr[static_cast<std::size_t>(v)])
                if (!seen.count(w) && (m.positions[static_cast<std::size_t>(w)] - c).norm() <= kProposalSnapMm) {
                    seen[w] = 1;
                    st.push_back(w);
                }
        }
        p = m.positions[static_cast<std::size_t>(bestv)];
    }
    auto traced = tracer.trace_closed(picks);
    if (traced) return std::move(traced->points);
    std::vector<Eigen::Vector3d> out = resample_closed(best, opt.sample_spacing_mm);
    smooth_on_surface(out, tracer.bvh(), std::max(opt.smoothing_iterations, 3));
    return out;
}

}  // namespace crownprep::geo
