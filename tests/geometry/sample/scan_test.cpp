#include "geometry/sample/molar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <unordered_map>

namespace crownprep::geo {
namespace {

using V3 = Eigen::Vector3d;

const MolarAnatomy& sample_molar() {
    static const MolarAnatomy a = [] {
        auto r = make_molar(molar_params_from_seed(2));
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(*r) : MolarAnatomy{};
    }();
    return a;
}

int components(const TriMesh& m) {
    std::vector<int> parent(m.n_vertices());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    for (auto e : m.edges()) parent[find(e.v0().idx())] = find(e.v1().idx());
    int n = 0;
    for (auto v : m.vertices()) n += find(v.idx()) == v.idx();
    return n;
}

int boundary_loops(const TriMesh& m) {
    std::vector<bool> seen(m.n_halfedges(), false);
    int loops = 0;
    for (auto he : m.halfedges()) {
        if (!he.is_boundary() || seen[he.idx()]) continue;
        ++loops;
        auto h = he;
        do {
            seen[h.idx()] = true;
            h = h.next();
        } while (h != he);
    }
    return loops;
}

// Nearest-vertex queries through a uniform hash grid (cell `cell` mm).
struct VertexGrid {
    double cell;
    std::unordered_map<std::uint64_t, std::vector<V3>> bins;
    std::uint64_t key(long x, long y, long z) const {
        return (static_cast<std::uint64_t>(x + 100000) * 200003u +
                static_cast<std::uint64_t>(y + 100000)) *
                   200003u +
               static_cast<std::uint64_t>(z + 100000);
    }
    VertexGrid(const TriMesh& m, double c) : cell(c) {
        for (auto v : m.vertices()) {
            const V3 p = to_eigen(m.point(v));
            bins[key(std::lround(std::floor(p.x() / cell)), std::lround(std::floor(p.y() / cell)),
                     std::lround(std::floor(p.z() / cell)))]
                .push_back(p);
        }
    }
    double nearest(const V3& p) const {
        const long cx = std::lround(std::floor(p.x() / cell)),
                   cy = std::lround(std::floor(p.y() / cell)),
                   cz = std::lround(std::floor(p.z() / cell));
        double best = 1e18;
        for (long dx = -1; dx <= 1; ++dx)
            for (long dy = -1; dy <= 1; ++dy)
                for (long dz = -1; dz <= 1; ++dz) {
                    auto it = bins.find(key(cx + dx, cy + dy, cz + dz));
                    if (it == bins.end()) continue;
                    for (const V3& q : it->second) best = std::min(best, (q - p).squaredNorm());
                }
        return std::sqrt(best);
    }
};

const TriMesh& default_scan() {
    static const TriMesh scan = [] {
        auto r = make_scan(sample_molar(), ScanOptions{});
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(*r) : TriMesh{};
    }();
    return scan;
}

TEST(Scan, IsOneOpenConnectedMesh) {
    const TriMesh& s = default_scan();
    EXPECT_GE(s.n_faces(), 100000u);
    EXPECT_EQ(components(s), 1);
    EXPECT_EQ(boundary_loops(s), 1);  // only the cut rim of the gum patch
    for (auto v : s.vertices()) ASSERT_TRUE(s.is_manifold(v));
    double edge = 0;
    for (auto e : s.edges()) edge += s.calc_edge_length(e);
    edge /= static_cast<double>(s.n_edges());
    EXPECT_GT(edge, 0.07);
    EXPECT_LT(edge, 0.13);
    // Gum patch a few mm around the crown: roughly 20 x 14 mm and more with the neighbours.
    const BoundingBox box = bounding_box(s);
    EXPECT_GT(box.size().x(), 18.0);
    EXPECT_GT(box.size().y(), 14.0);
    EXPECT_LT(box.size().y(), 18.0);
}

TEST(Scan, CrownMatchesTheToothWithinNoise) {
    const MolarAnatomy& a = sample_molar();
    const ScanOptions opt;
    const TriMesh& s = default_scan();
    const VertexGrid grid(s, 0.25);
    const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
    double margin_z_max = -1e9;
    for (const V3& p : a.gingival_margin) margin_z_max = std::max(margin_z_max, (to_local * p).z());
    int checked = 0;
    double sum2 = 0.0;
    for (auto v : a.tooth.vertices()) {
        const V3 p = to_eigen(a.tooth.point(v));
        if ((to_local * p).z() < margin_z_max + 0.3 || v.idx() % 7) continue;
        ++checked;
        const double d = grid.nearest(p);
        sum2 += d * d;
        ASSERT_LT(d, 4.0 * opt.noise_mm) << "tooth vertex " << v.idx();
    }
    EXPECT_GT(checked, 1000);
    const double rms = std::sqrt(sum2 / checked);  // the noise is there, with the asked sigma
    EXPECT_GT(rms, 0.7 * opt.noise_mm);
    EXPECT_LT(rms, 1.3 * opt.noise_mm);
}

TEST(Scan, WithoutNoiseTheCrownIsTheTooth) {
    const MolarAnatomy& a = sample_molar();
    auto r =
        make_scan(a, ScanOptions{.edge_mm = 0.1, .noise_mm = 0.0, .neighbours = false, .seed = 1});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(components(*r), 1);
    EXPECT_EQ(boundary_loops(*r), 1);
    const VertexGrid grid(*r, 0.25);
    // Every margin point is a scan vertex: the gum starts exactly at the margin.
    for (std::size_t i = 0; i < a.gingival_margin.size(); i += 5)
        EXPECT_LT(grid.nearest(a.gingival_margin[i]), 1e-9);
    EXPECT_LT(r->n_faces(), default_scan().n_faces());  // no neighbour stumps
}

TEST(Scan, GumLiesBelowTheMarginNearTheTooth) {
    // The gum leaves the margin downwards (a concave crease, not a ledge above it).
    const MolarAnatomy& a = sample_molar();
    const TriMesh& s = default_scan();
    double margin_z_min = 1e9;
    for (const V3& p : a.gingival_margin) margin_z_min = std::min(margin_z_min, p.z());
    const V3 c = a.axis_origin;
    int below = 0, total = 0;
    for (auto v : s.vertices()) {
        const V3 p = to_eigen(s.point(v));
        const double r = std::hypot(p.x() - c.x(), p.y() - c.y());
        if (std::abs(p.y() - c.y()) > 6.5 &&
            std::abs(p.x() - c.x()) < 3.0) {  // buccal / lingual gum
            ++total;
            below += p.z() < margin_z_min;
        }
        (void)r;
    }
    ASSERT_GT(total, 100);
    EXPECT_EQ(below, total);
}

TEST(Scan, DeterministicPerSeed) {
    const MolarAnatomy& a = sample_molar();
    auto r1 = make_scan(a, ScanOptions{});
    auto r2 = make_scan(a, ScanOptions{});
    ASSERT_TRUE(r1 && r2);
    ASSERT_EQ(r1->n_vertices(), r2->n_vertices());
    for (auto v : r1->vertices()) ASSERT_EQ(r1->point(v), r2->point(v));
}

TEST(Scan, BadOptionsAreInvalidInput) {
    const MolarAnatomy& a = sample_molar();
    EXPECT_EQ(make_scan(a, ScanOptions{.edge_mm = 0.0}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(make_scan(a, ScanOptions{.edge_mm = 0.1, .noise_mm = -1.0}).error().code,
              ErrorCode::InvalidInput);
    EXPECT_EQ(make_scan(MolarAnatomy{}, ScanOptions{}).error().code, ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep::geo
