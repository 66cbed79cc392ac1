// split_nonmanifold_vertices and keep_large_components on small soups with a known answer.

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/mesh_ops/manifold_repair.h"

using namespace crownprep::geo;

namespace {

/// A closed, outward tetrahedron with its right-angle corner at `offset` (or, with
/// `shared_corner`, at that existing vertex instead).
void add_tetrahedron(MeshArrays& m, const Eigen::Vector3d& offset, double size,
                     std::optional<std::uint32_t> shared_corner = std::nullopt) {
    std::array<std::uint32_t, 4> v{};
    const Eigen::Vector3d corners[4] = {{0, 0, 0}, {size, 0, 0}, {0, size, 0}, {0, 0, size}};
    for (int k = 0; k < 4; ++k) {
        if (k == 0 && shared_corner) {
            v[0] = *shared_corner;
            continue;
        }
        v[std::size_t(k)] = std::uint32_t(m.positions.size());
        m.positions.push_back(offset + corners[k]);
    }
    m.triangles.push_back({v[0], v[2], v[1]});
    m.triangles.push_back({v[0], v[1], v[3]});
    m.triangles.push_back({v[0], v[3], v[2]});
    m.triangles.push_back({v[1], v[2], v[3]});
}

/// `m` becomes a half-edge mesh with no face dropped: `pieces` closed components.
void expect_closed_pieces(const MeshArrays& m, std::size_t pieces) {
    MeshBuildStats stats;
    auto mesh = build_trimesh(m, nullptr, &stats);
    ASSERT_TRUE(mesh);
    EXPECT_EQ(stats.nonmanifold_faces_dropped, 0u);
    const MeshInfo info = analyze_mesh(*mesh);
    EXPECT_EQ(info.boundary_edges, 0u);
    EXPECT_EQ(info.components, pieces);
}

}  // namespace

// Two tetrahedra touching at one vertex (a bow tie): OpenMesh would drop faces there; split,
// both are closed and nothing is dropped, even through STL (the copies are moved apart).
TEST(ManifoldRepair, TwoSheetsTouchingAtAVertexComeApart) {
    MeshArrays m;
    add_tetrahedron(m, {0, 0, 0}, 1.0);
    // The second one's corner 0 is the first one's corner 3 at (0,0,1), growing upwards.
    add_tetrahedron(m, {0, 0, 1}, 1.0, 3u);
    MeshBuildStats before;
    {
        auto joined = build_trimesh(m, nullptr, &before);
        ASSERT_TRUE(joined);
    }
    EXPECT_GT(before.nonmanifold_faces_dropped, 0u);  // the problem this solves
    EXPECT_EQ(split_nonmanifold_vertices(m, 1e-4), 1u);
    EXPECT_EQ(m.positions.size(), 8u);
    expect_closed_pieces(m, 2);
    // The two copies of the shared corner are 0.1 um apart at most 2e-4 from where it was.
    EXPECT_GT((m.positions[3] - m.positions[7]).norm(), 1e-4);
    EXPECT_LT((m.positions[3] - Eigen::Vector3d(0, 0, 1)).norm(), 1.01e-4);
    // A manifold soup is left alone.
    MeshArrays single;
    add_tetrahedron(single, {0, 0, 0}, 1.0);
    EXPECT_EQ(split_nonmanifold_vertices(single, 1e-4), 0u);
    EXPECT_EQ(single.positions[0], Eigen::Vector3d(0, 0, 0));
}

// Two closed boxes sharing one edge (four faces on it): paired by direction, the sheets come
// apart at the edge's ends.
TEST(ManifoldRepair, AnEdgeOfFourFacesIsSplitIntoTwoEdges) {
    // The unit cube (corner at the origin) and a copy moved by (1, 1, 0): they share the
    // vertical edge x = y = 1.
    const MeshArrays a = to_arrays(crownprep::fixtures::cube(1.0));
    MeshArrays b = a;
    for (auto& p : b.positions) p += Eigen::Vector3d(1.0, 1.0, 0.0);
    MeshArrays m = a;
    std::vector<std::uint32_t> remap(b.positions.size());
    for (std::size_t i = 0; i < b.positions.size(); ++i) {
        remap[i] = UINT32_MAX;
        for (std::size_t j = 0; j < a.positions.size(); ++j)
            if ((a.positions[j] - b.positions[i]).norm() < 1e-12) remap[i] = std::uint32_t(j);
        if (remap[i] == UINT32_MAX) {
            remap[i] = std::uint32_t(m.positions.size());
            m.positions.push_back(b.positions[i]);
        }
    }
    for (const auto& t : b.triangles)
        m.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    ASSERT_EQ(m.positions.size(), 14u);  // two corners shared
    MeshBuildStats before;
    ASSERT_TRUE(build_trimesh(m, nullptr, &before));
    EXPECT_GT(before.nonmanifold_faces_dropped, 0u);
    EXPECT_EQ(split_nonmanifold_vertices(m, 1e-4), 2u);
    expect_closed_pieces(m, 2);
}

TEST(ManifoldRepair, SpecksUnderTheFractionGoAndTheirVolumeIsReported) {
    MeshArrays m;
    add_tetrahedron(m, {0, 0, 0}, 3.0);   // 4.5 mm3
    add_tetrahedron(m, {10, 0, 0}, 0.1);  // 1/6000 mm3: a speck
    add_tetrahedron(m, {20, 0, 0}, 0.3);  // 0.0045 mm3: 1e-3 of the largest, kept
    const ComponentDrop d = keep_large_components(m, 1e-3);
    EXPECT_EQ(d.components, 3u);
    EXPECT_EQ(d.dropped, 1u);
    EXPECT_NEAR(d.dropped_volume_mm3, 0.001 / 6.0, 1e-12);
    EXPECT_EQ(m.triangles.size(), 8u);
    EXPECT_EQ(m.positions.size(), 8u);  // the speck's vertices are gone too
    for (const auto& t : m.triangles)
        for (auto v : t) EXPECT_LT(v, m.positions.size());
    // min_fraction 0 keeps everything and only counts.
    add_tetrahedron(m, {30, 0, 0}, 0.01);
    const ComponentDrop none = keep_large_components(m, 0.0);
    EXPECT_EQ(none.components, 3u);
    EXPECT_EQ(none.dropped, 0u);
    EXPECT_EQ(m.triangles.size(), 12u);
}
