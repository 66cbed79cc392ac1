// The repairs every reader shares, between the parsed soup and the TriMesh. The common case (a
// clean, consistently oriented mesh) takes a fast path: build once, check the sign of the volume
// of each closed component. Only when OpenMesh refuses faces do we pay for the edge map, the
// duplicate search and the orientation BFS, then build again.

#include <algorithm>
#include <numeric>
#include <string>

#include <Eigen/Geometry>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

struct UnionFind {
    std::vector<std::uint32_t> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    std::uint32_t find(std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

double signed_volume6(const MeshArrays& s, const std::array<std::uint32_t, 3>& t) {
    return s.positions[t[0]].dot(s.positions[t[1]].cross(s.positions[t[2]]));
}

/// Drops faces repeating a vertex and faces equal (as vertex sets) to an earlier one.
void drop_degenerate_and_duplicates(MeshArrays& s, std::size_t& degenerate,
                                    std::size_t& duplicates) {
    std::vector<std::pair<std::array<std::uint32_t, 3>, std::uint32_t>> keys;
    keys.reserve(s.triangles.size());
    std::vector<char> keep(s.triangles.size(), 1);
    for (std::uint32_t f = 0; f < s.triangles.size(); ++f) {
        auto t = s.triangles[f];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            keep[f] = 0;
            ++degenerate;
            continue;
        }
        std::sort(t.begin(), t.end());
        keys.emplace_back(t, f);
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i)
        if (keys[i].first == keys[i - 1].first) {
            keep[keys[i].second] = 0;
            ++duplicates;
        }
    std::size_t out = 0;
    for (std::size_t f = 0; f < s.triangles.size(); ++f)
        if (keep[f]) s.triangles[out++] = s.triangles[f];
    s.triangles.resize(out);
}

/// Makes orientation consistent across manifold edges (BFS over faces per component).
/// Returns the number of faces flipped.
std::size_t orient_consistently(MeshArrays& s) {
    // Half-edge records sorted by undirected edge key: (key, face, directed a<b?).
    struct Half {
        std::uint64_t key;
        std::uint32_t face;
        bool forward;
    };
    std::vector<Half> halves;
    halves.reserve(3 * s.triangles.size());
    for (std::uint32_t f = 0; f < s.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = s.triangles[f][k], b = s.triangles[f][(k + 1) % 3];
            const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            halves.push_back({key, f, a < b});
        }
    std::sort(halves.begin(), halves.end(),
              [](const Half& x, const Half& y) { return x.key < y.key; });
    // Face adjacency across manifold edges only (exactly two faces).
    std::vector<std::vector<std::pair<std::uint32_t, bool>>> adj(s.triangles.size());
    for (std::size_t i = 0; i < halves.size();) {
        std::size_t j = i;
        while (j < halves.size() && halves[j].key == halves[i].key) ++j;
        if (j - i == 2) {
            // same_direction: both faces traverse the edge the same way => inconsistent pair.
            const bool same = halves[i].forward == halves[i + 1].forward;
            adj[halves[i].face].emplace_back(halves[i + 1].face, same);
            adj[halves[i + 1].face].emplace_back(halves[i].face, same);
        }
        i = j;
    }
    std::vector<signed char> flip(s.triangles.size(), -1);  // -1 unvisited, 0 keep, 1 flip
    std::size_t flipped = 0;
    std::vector<std::uint32_t> queue;
    for (std::uint32_t seed = 0; seed < s.triangles.size(); ++seed) {
        if (flip[seed] >= 0) continue;
        // Flip the minority of each component, so a mostly-right mesh changes few faces.
        std::vector<std::uint32_t> members;
        flip[seed] = 0;
        queue.assign(1, seed);
        while (!queue.empty()) {
            const std::uint32_t f = queue.back();
            queue.pop_back();
            members.push_back(f);
            for (auto [g, same] : adj[f]) {
                if (flip[g] >= 0) continue;
                flip[g] = static_cast<signed char>(same ? !flip[f] : flip[f]);
                queue.push_back(g);
            }
        }
        std::size_t ones = 0;
        for (auto f : members) ones += flip[f];
        const bool invert = 2 * ones > members.size();
        for (auto f : members)
            if ((flip[f] == 1) != invert) {
                std::swap(s.triangles[f][1], s.triangles[f][2]);
                ++flipped;
            }
    }
    return flipped;
}

/// Flips every closed edge-connected component whose signed volume is negative.
/// Returns the number of components flipped.
std::size_t flip_inward_components(MeshArrays& s) {
    UnionFind uf(s.positions.size());
    for (const auto& t : s.triangles) {
        uf.unite(t[0], t[1]);
        uf.unite(t[1], t[2]);
    }
    // Open-ness per component: an edge used by one face only (any direction).
    std::vector<std::uint64_t> edges;
    edges.reserve(3 * s.triangles.size());
    for (const auto& t : s.triangles)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t[k], b = t[(k + 1) % 3];
            edges.push_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b));
        }
    std::sort(edges.begin(), edges.end());
    std::vector<char> open(s.positions.size(), 0);
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        if (j - i == 1) open[uf.find(static_cast<std::uint32_t>(edges[i] >> 32))] = 1;
        i = j;
    }
    std::vector<double> volume(s.positions.size(), 0.0);
    for (const auto& t : s.triangles) volume[uf.find(t[0])] += signed_volume6(s, t);
    std::vector<char> counted(s.positions.size(), 0);
    std::size_t components = 0;
    for (auto& t : s.triangles) {
        const std::uint32_t r = uf.find(t[0]);
        if (!open[r] && volume[r] < 0) {
            std::swap(t[1], t[2]);
            if (!counted[r]) {
                counted[r] = 1;
                ++components;
            }
        }
    }
    return components;
}

/// Fast check on a built mesh: does any closed component have negative volume?
bool has_inward_closed_component(const TriMesh& mesh) {
    UnionFind uf(mesh.n_vertices());
    for (auto e : mesh.edges())
        uf.unite(static_cast<std::uint32_t>(e.v0().idx()),
                 static_cast<std::uint32_t>(e.v1().idx()));
    std::vector<char> open(mesh.n_vertices(), 0);
    for (auto h : mesh.halfedges())
        if (h.is_boundary()) open[uf.find(static_cast<std::uint32_t>(h.from().idx()))] = 1;
    std::vector<double> volume(mesh.n_vertices(), 0.0);
    for (auto f : mesh.faces()) {
        auto h = f.halfedge();
        const auto& a = mesh.point(h.from());
        const auto& b = mesh.point(h.to());
        const auto& c = mesh.point(h.next().to());
        volume[uf.find(static_cast<std::uint32_t>(h.from().idx()))] +=
            OpenMesh::dot(a, OpenMesh::cross(b, c));
    }
    for (std::size_t r = 0; r < volume.size(); ++r)
        if (uf.find(static_cast<std::uint32_t>(r)) == r && !open[r] && volume[r] < 0) return true;
    return false;
}

}  // namespace

Result<TriMesh> finish_mesh(const MeshArrays& soup, Report& report,
                            const MeshReadOptions& options) {
    if (soup.triangles.empty())
        return make_error(ErrorCode::InvalidInput, "no triangles (the file holds no faces)");
    for (std::size_t i = 0; i < soup.positions.size(); ++i)
        if (!soup.positions[i].allFinite())
            return make_error(
                ErrorCode::InvalidInput,
                "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
    for (std::size_t f = 0; f < soup.triangles.size(); ++f)
        for (auto v : soup.triangles[f])
            if (v >= soup.positions.size())
                return make_error(ErrorCode::InvalidInput,
                                  "face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(v) + " but there are only " +
                                      std::to_string(soup.positions.size()) + " vertices");

    // Fast path: OpenMesh accepts everything, so orientation is already consistent.
    MeshBuildStats stats;
    auto first = build_trimesh(soup, nullptr, &stats);
    if (!first) return first.error();
    if (stats.nonmanifold_faces_dropped == 0) {
        if (stats.degenerate_faces_dropped)
            report.warn(std::to_string(stats.degenerate_faces_dropped) +
                        " degenerate faces (a repeated vertex) dropped");
        if (!options.repair_orientation || !has_inward_closed_component(*first)) {
            if (first->n_faces() == 0)
                return make_error(ErrorCode::InvalidInput,
                                  "no triangles left after dropping degenerate faces");
            return first;
        }
    }

    MeshArrays s = soup;
    std::size_t degenerate = 0, duplicates = 0;
    drop_degenerate_and_duplicates(s, degenerate, duplicates);
    if (degenerate)
        report.warn(std::to_string(degenerate) + " degenerate faces (a repeated vertex) dropped");
    if (duplicates) report.warn(std::to_string(duplicates) + " duplicated faces dropped");
    if (s.triangles.empty())
        return make_error(ErrorCode::InvalidInput,
                          "no triangles left after dropping degenerate faces");
    if (options.repair_orientation) {
        if (const std::size_t flipped = orient_consistently(s))
            report.warn(std::to_string(flipped) + " faces re-oriented to match their neighbours");
        if (const std::size_t inward = flip_inward_components(s))
            report.warn(std::to_string(inward) +
                        " closed components had inward-facing normals (negative volume); flipped");
    }
    auto mesh = build_trimesh(s, &report, nullptr);
    if (!mesh) return mesh.error();
    if (mesh->n_faces() == 0)
        return make_error(ErrorCode::InvalidInput, "no triangles left after the repairs");
    return mesh;
}

}  // namespace crownprep::geo::io_detail
