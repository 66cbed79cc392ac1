#include "geometry/evaluate/mesh_slicer.h"

#include <algorithm>
#include <unordered_map>
#include <utility>

namespace crownprep::geo {

MeshSlicer::MeshSlicer(MeshArrays mesh) : mesh_(std::move(mesh)) {
    // Unique undirected edges by sorting (a, b, face, corner) records.
    struct Rec {
        std::uint32_t a, b, face, corner;
    };
    std::vector<Rec> recs;
    recs.reserve(mesh_.triangles.size() * 3);
    for (std::uint32_t f = 0; f < mesh_.triangles.size(); ++f)
        for (std::uint32_t c = 0; c < 3; ++c) {
            std::uint32_t a = mesh_.triangles[f][c], b = mesh_.triangles[f][(c + 1) % 3];
            if (a > b) std::swap(a, b);
            recs.push_back({a, b, f, c});
        }
    std::sort(recs.begin(), recs.end(),
              [](const Rec& x, const Rec& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    face_edges_.assign(mesh_.triangles.size(), {0, 0, 0});
    for (std::size_t i = 0; i < recs.size(); ++i) {
        if (i == 0 || recs[i].a != recs[i - 1].a || recs[i].b != recs[i - 1].b)
            edges_.push_back({recs[i].a, recs[i].b});
        face_edges_[recs[i].face][recs[i].corner] = static_cast<std::uint32_t>(edges_.size() - 1);
    }
}

std::vector<SlicePolyline> MeshSlicer::slice(const Eigen::Vector3d& normal, double offset) const {
    const auto& V = mesh_.positions;
    auto side = [&](std::uint32_t v) { return normal.dot(V[v]) - offset >= 0.0; };

    // Each crossed face contributes one segment between two crossed edges. A crossed edge of a
    // closed manifold borders two crossed faces: link them through the edge.
    struct Link {
        std::uint32_t face[2] = {0, 0};
        int count = 0;
    };
    std::unordered_map<std::uint32_t, Link> by_edge;
    std::vector<std::pair<std::uint32_t, std::array<std::uint32_t, 2>>>
        segments;  // face, its two edges
    for (std::uint32_t f = 0; f < mesh_.triangles.size(); ++f) {
        const auto& tri = mesh_.triangles[f];
        const bool s0 = side(tri[0]), s1 = side(tri[1]), s2 = side(tri[2]);
        if (s0 == s1 && s1 == s2) continue;
        std::array<std::uint32_t, 2> crossed{};
        int n = 0;
        if (s0 != s1) crossed[n++] = face_edges_[f][0];
        if (s1 != s2) crossed[n++] = face_edges_[f][1];
        if (s2 != s0 && n < 2) crossed[n++] = face_edges_[f][2];
        const std::uint32_t seg = static_cast<std::uint32_t>(segments.size());
        segments.push_back({f, crossed});
        for (std::uint32_t e : crossed) {
            Link& l = by_edge[e];
            if (l.count < 2) l.face[l.count] = seg;
            ++l.count;
        }
    }

    auto point_on = [&](std::uint32_t e) {
        SlicePoint p;
        p.a = edges_[e][0];
        p.b = edges_[e][1];
        const double da = normal.dot(V[p.a]) - offset, db = normal.dot(V[p.b]) - offset;
        p.t = std::clamp(da / (da - db), 0.0, 1.0);
        p.position = (1.0 - p.t) * V[p.a] + p.t * V[p.b];
        return p;
    };

    std::vector<char> used(segments.size(), 0);
    std::vector<SlicePolyline> out;
    auto other_segment = [&](std::uint32_t e, std::uint32_t seg) -> long {
        const Link& l = by_edge[e];
        if (l.count != 2) return -1;  // a boundary edge (open mesh) or a non-manifold one
        return l.face[0] == seg ? l.face[1] : l.face[0];
    };
    auto other_edge = [&](std::uint32_t seg, std::uint32_t e) {
        return segments[seg].second[0] == e ? segments[seg].second[1] : segments[seg].second[0];
    };
    for (std::uint32_t s0 = 0; s0 < segments.size(); ++s0) {
        if (used[s0]) continue;
        used[s0] = 1;
        // Walk forward from edge 1 of the seed, then backward from edge 0 if the chain is open.
        std::vector<std::uint32_t> forward{segments[s0].second[0], segments[s0].second[1]};
        bool closed = false;
        std::uint32_t seg = s0, e = segments[s0].second[1];
        while (true) {
            const long next = other_segment(e, seg);
            if (next < 0) break;
            if (static_cast<std::uint32_t>(next) == s0) {
                closed = true;
                break;
            }
            if (used[next]) break;
            used[next] = 1;
            seg = static_cast<std::uint32_t>(next);
            e = other_edge(seg, e);
            forward.push_back(e);
        }
        std::vector<std::uint32_t> backward;
        if (!closed) {
            seg = s0;
            e = segments[s0].second[0];
            while (true) {
                const long next = other_segment(e, seg);
                if (next < 0 || used[next]) break;
                used[next] = 1;
                seg = static_cast<std::uint32_t>(next);
                e = other_edge(seg, e);
                backward.push_back(e);
            }
        }
        SlicePolyline pl;
        pl.closed = closed;
        pl.points.reserve(forward.size() + backward.size());
        for (auto it = backward.rbegin(); it != backward.rend(); ++it)
            pl.points.push_back(point_on(*it));
        for (std::size_t i = 0; i < forward.size(); ++i) {
            if (closed && i + 1 == forward.size()) break;  // the closing edge repeats the first
            pl.points.push_back(point_on(forward[i]));
        }
        out.push_back(std::move(pl));
    }
    return out;
}

}  // namespace crownprep::geo
