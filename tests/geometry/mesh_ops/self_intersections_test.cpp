#include "geometry/mesh_ops/self_intersections.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fixtures/fixtures.h"
#include "geometry/core/primitives.h"

namespace crownprep::geo {
namespace {

MeshArrays two_triangles(const std::array<Eigen::Vector3d, 6>& p) {
    MeshArrays m;
    m.positions.assign(p.begin(), p.end());
    m.triangles = {{0, 1, 2}, {3, 4, 5}};
    return m;
}

TEST(SelfIntersections, ClosedMeshesHaveNone) {
    for (const MeshArrays& m : {make_icosphere(4, 2.0), to_arrays(fixtures::cube(1.0)),
                                to_arrays(fixtures::tetrahedron())}) {
        auto r = find_self_intersections(m);
        ASSERT_TRUE(r);
        EXPECT_EQ(r->intersecting_pairs, 0u);
        EXPECT_EQ(r->degenerate_triangles, 0u);
    }
}

TEST(SelfIntersections, TwoSpheresThroughEachOther) {
    MeshArrays a = make_icosphere(3, 1.0);
    const MeshArrays b = make_icosphere(3, 1.0);
    const auto off = static_cast<std::uint32_t>(a.positions.size());
    for (const auto& p : b.positions) a.positions.push_back(p + Eigen::Vector3d(1.2, 0.05, 0.03));
    for (const auto& t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    auto r = find_self_intersections(a);
    ASSERT_TRUE(r);
    // The intersection curve is a circle of radius sqrt(1 - 0.6²) = 0.8: many pairs, all across.
    EXPECT_GT(r->intersecting_pairs, 20u);
    for (auto [f, g] : r->pairs) EXPECT_TRUE((f < b.triangles.size()) != (g < b.triangles.size()));
    // Apart: none.
    for (std::size_t v = off; v < a.positions.size(); ++v) a.positions[v].x() += 1.0;
    EXPECT_EQ(find_self_intersections(a)->intersecting_pairs, 0u);
}

TEST(SelfIntersections, PairCases) {
    using V = Eigen::Vector3d;
    // Crossing: one triangle pierces the other.
    EXPECT_EQ(
        find_self_intersections(two_triangles({V(0, 0, 0), V(2, 0, 0), V(0, 2, 0), V(0.5, 0.5, -1),
                                               V(0.5, 0.5, 1), V(1.5, 0.5, 0.2)}))
            ->intersecting_pairs,
        1u);
    // Apart by 0.1 mm.
    EXPECT_EQ(
        find_self_intersections(two_triangles({V(0, 0, 0), V(2, 0, 0), V(0, 2, 0), V(0.5, 0.5, 0.1),
                                               V(1.5, 0.5, 0.1), V(0.5, 1.5, 0.1)}))
            ->intersecting_pairs,
        0u);
    // A vertex touching a face counts (a defect of a closed mesh).
    EXPECT_EQ(
        find_self_intersections(two_triangles({V(0, 0, 0), V(2, 0, 0), V(0, 2, 0), V(0.5, 0.5, 0),
                                               V(0.5, 0.5, 1), V(1.5, 0.5, 1)}))
            ->intersecting_pairs,
        1u);
    // Coplanar overlap.
    EXPECT_EQ(
        find_self_intersections(two_triangles({V(0, 0, 0), V(2, 0, 0), V(0, 2, 0), V(0.5, 0.5, 0),
                                               V(2.5, 0.5, 0), V(0.5, 2.5, 0)}))
            ->intersecting_pairs,
        1u);
    // Duplicate vertices at one position are not "shared": the two touch there.
    EXPECT_EQ(find_self_intersections(two_triangles({V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0, 0, 0),
                                                     V(-1, 0, 0.5), V(0, -1, 0.5)}))
                  ->intersecting_pairs,
              1u);
}

TEST(SelfIntersections, SharedVertexAndEdgeRules) {
    using V = Eigen::Vector3d;
    MeshArrays m;
    // A shared vertex 0 and nothing else: fine.
    m.positions = {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(-1, 0, 0.3), V(0, -1, 0.3)};
    m.triangles = {{0, 1, 2}, {0, 3, 4}};
    EXPECT_EQ(find_self_intersections(m)->intersecting_pairs, 0u);
    // Shared vertex, but the second triangle passes through the first.
    m.positions = {V(0, 0, 0), V(2, 0, 0), V(0, 2, 0), V(1, 1, -1), V(1, 1, 1)};
    m.triangles = {{0, 1, 2}, {0, 3, 4}};
    EXPECT_EQ(find_self_intersections(m)->intersecting_pairs, 1u);
    // A shared edge with a fold: coplanar, third vertices on the same side.
    m.positions = {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.5, 0.5, 0)};
    m.triangles = {{0, 1, 2}, {1, 0, 3}};
    EXPECT_EQ(find_self_intersections(m)->intersecting_pairs, 1u);
    // A shared edge, flat and unfolded: fine.
    m.positions = {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.5, -1, 0)};
    EXPECT_EQ(find_self_intersections(m)->intersecting_pairs, 0u);
    // A shared edge, bent 90°: fine.
    m.positions = {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.5, 0, 1)};
    EXPECT_EQ(find_self_intersections(m)->intersecting_pairs, 0u);
}

TEST(SelfIntersections, BadAndDegenerateInput) {
    MeshArrays m;
    EXPECT_TRUE(find_self_intersections(m));  // empty: nothing to find
    m.positions = {{0, 0, 0}, {1, 0, 0}};
    m.triangles = {{0, 1, 2}};
    EXPECT_EQ(find_self_intersections(m).error().code, ErrorCode::InvalidInput);
    m.positions = {{0, 0, 0}, {1, 0, 0}, {std::nan(""), 0, 0}};
    EXPECT_EQ(find_self_intersections(m).error().code, ErrorCode::InvalidInput);
    m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};  // collinear: degenerate, skipped
    auto r = find_self_intersections(m);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->degenerate_triangles, 1u);
}

}  // namespace
}  // namespace crownprep::geo
