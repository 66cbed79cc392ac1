#include "geometry/evaluate/mesh_slicer.h"

#include <Eigen/Geometry>

#include <algorithm>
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
    build_bounds();
}

MeshSlicer::MeshSlicer(const TriMesh& m) {
    mesh_.positions.resize(m.n_vertices());
    for (auto v : m.vertices()) mesh_.positions[v.idx()] = to_eigen(m.point(v));
    edges_.resize(m.n_edges());
    for (auto e : m.edges()) {
        std::uint32_t a = m.from_vertex_handle(m.halfedge_handle(e, 0)).idx();
        std::uint32_t b = m.to_vertex_handle(m.halfedge_handle(e, 0)).idx();
        if (a > b) std::swap(a, b);
        edges_[e.idx()] = {a, b};
    }
    mesh_.triangles.reserve(m.n_faces());
    face_edges_.reserve(m.n_faces());
    for (auto f : m.faces()) {
        if (m.status(f).deleted()) continue;
        std::array<std::uint32_t, 3> tri{}, fe{};
        int k = 0;
        for (auto h : m.fh_range(f)) {
            if (k == 3) break;
            tri[k] = static_cast<std::uint32_t>(m.from_vertex_handle(h).idx());
            fe[k] = static_cast<std::uint32_t>(m.edge_handle(h).idx());
            ++k;
        }
        mesh_.triangles.push_back(tri);
        face_edges_.push_back(fe);
    }
    build_bounds();
}

void MeshSlicer::build_bounds() {
    bounds_.resize(mesh_.triangles.size());
    for (std::size_t f = 0; f < mesh_.triangles.size(); ++f) {
        const auto& t = mesh_.triangles[f];
        const Eigen::Vector3d c =
            (mesh_.positions[t[0]] + mesh_.positions[t[1]] + mesh_.positions[t[2]]) / 3.0;
        double r = 0.0;
        for (auto v : t) r = std::max(r, (mesh_.positions[v] - c).norm());
        bounds_[f] = {c.x(), c.y(), c.z(), r * (1.0 + 1e-9) + 1e-12};
    }
}

std::vector<SlicePolyline> MeshSlicer::slice(const Eigen::Vector3d& normal, double offset) const {
    return slice(normal, offset, nullptr, Eigen::Vector3d::Zero(), 0.0);
}

std::vector<SlicePolyline> MeshSlicer::slice(const Eigen::Vector3d& normal, double offset,
                                             const std::vector<std::uint32_t>* faces,
                                             const Eigen::Vector3d& limit_direction,
                                             double limit) const {
    const auto& V = mesh_.positions;
    auto side = [&](std::uint32_t v) { return normal.dot(V[v]) - offset >= 0.0; };
    const double scale = normal.norm();

    // Each crossed face contributes one segment between two crossed edges; a crossed edge of a
    // closed manifold borders exactly two crossed faces, which the walk links through it. The
    // bounding sphere of each face rejects most faces with one dot product.
    struct Segment {
        std::uint32_t edge[2];
        long next[2] = {-1, -1};  ///< the segment across edge[k]; -1 at a boundary
    };
    std::vector<Segment> segments;
    const std::size_t count = faces ? faces->size() : mesh_.triangles.size();
    const bool limited = limit_direction.squaredNorm() > 0.0;
    for (std::size_t k = 0; k < count; ++k) {
        const std::uint32_t f = faces ? (*faces)[k] : static_cast<std::uint32_t>(k);
        const auto& b = bounds_[f];
        const double d = normal.x() * b[0] + normal.y() * b[1] + normal.z() * b[2] - offset;
        if (std::abs(d) > b[3] * scale) continue;
        if (limited && limit_direction.x() * b[0] + limit_direction.y() * b[1] +
                               limit_direction.z() * b[2] - limit >
                           b[3])
            continue;
        const auto& tri = mesh_.triangles[f];
        const bool s0 = side(tri[0]), s1 = side(tri[1]), s2 = side(tri[2]);
        if (s0 == s1 && s1 == s2) continue;
        Segment seg{};
        int n = 0;
        if (s0 != s1) seg.edge[n++] = face_edges_[f][0];
        if (s1 != s2) seg.edge[n++] = face_edges_[f][1];
        if (s2 != s0 && n < 2) seg.edge[n++] = face_edges_[f][2];
        segments.push_back(seg);
    }
    {
        std::vector<std::array<std::uint32_t, 3>> ends;  // edge, segment, which end
        ends.reserve(segments.size() * 2);
        for (std::uint32_t k = 0; k < segments.size(); ++k)
            for (std::uint32_t j = 0; j < 2; ++j) ends.push_back({segments[k].edge[j], k, j});
        std::sort(ends.begin(), ends.end());
        for (std::size_t i = 0; i < ends.size();) {
            std::size_t j = i;
            while (j < ends.size() && ends[j][0] == ends[i][0]) ++j;
            if (j - i == 2) {  // a manifold edge: link; otherwise leave both ends open
                segments[ends[i][1]].next[ends[i][2]] = ends[i + 1][1];
                segments[ends[i + 1][1]].next[ends[i + 1][2]] = ends[i][1];
            }
            i = j;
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
    // Across edge e from segment s: the neighbour and the neighbour's other edge.
    auto across = [&](std::uint32_t s, std::uint32_t e, std::uint32_t& other_edge) -> long {
        const Segment& g = segments[s];
        const long n = g.edge[0] == e ? g.next[0] : g.next[1];
        if (n < 0) return -1;
        const Segment& h = segments[n];
        other_edge = h.edge[0] == e ? h.edge[1] : h.edge[0];
        return n;
    };

    std::vector<char> used(segments.size(), 0);
    std::vector<SlicePolyline> out;
    for (std::uint32_t s0 = 0; s0 < segments.size(); ++s0) {
        if (used[s0]) continue;
        used[s0] = 1;
        std::vector<std::uint32_t> forward{segments[s0].edge[0], segments[s0].edge[1]};
        bool closed = false;
        std::uint32_t seg = s0, e = segments[s0].edge[1];
        while (true) {
            std::uint32_t next_edge = 0;
            const long next = across(seg, e, next_edge);
            if (next < 0) break;
            if (static_cast<std::uint32_t>(next) == s0) {
                closed = true;
                break;
            }
            if (used[next]) break;
            used[next] = 1;
            seg = static_cast<std::uint32_t>(next);
            e = next_edge;
            forward.push_back(e);
        }
        std::vector<std::uint32_t> backward;
        if (!closed) {
            seg = s0;
            e = segments[s0].edge[0];
            while (true) {
                std::uint32_t next_edge = 0;
                const long next = across(seg, e, next_edge);
                if (next < 0 || used[next]) break;
                used[next] = 1;
                seg = static_cast<std::uint32_t>(next);
                e = next_edge;
                backward.push_back(e);
            }
        }
        SlicePolyline pl;
        pl.closed = closed;
        pl.points.reserve(forward.size() + backward.size());
        for (auto it = backward.rbegin(); it != backward.rend(); ++it)
            pl.points.push_back(point_on(*it));
        // A closed walk ends on the seed's first edge again: leave out the repeat.
        for (std::size_t i = 0; i < forward.size(); ++i) {
            if (closed && i + 1 == forward.size() && forward[i] == forward[0]) break;
            pl.points.push_back(point_on(forward[i]));
        }
        out.push_back(std::move(pl));
    }
    return out;
}

}  // namespace crownprep::geo
