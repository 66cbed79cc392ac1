#include "geometry/mesh_ops/decimate.h"

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"

namespace crownprep::geo {
namespace {

TEST(Decimate, ReachesTheTargetAndStaysClosed) {
    TriMesh m = fixtures::icosphere(5, 4.0);  // 20480 faces
    const double v0 = *analyze_mesh(m).volume_mm3;
    auto r = decimate(m, {.target_faces = 2000});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->faces_before, 20480u);
    EXPECT_TRUE(r->reached_target);
    const MeshInfo info = analyze_mesh(m);
    EXPECT_LE(info.faces, 2000u);
    EXPECT_GE(info.faces, 1900u);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.nonmanifold_vertices, 0u);
    EXPECT_EQ(info.euler_characteristic, 2);
    EXPECT_NEAR(*info.volume_mm3, v0, 0.02 * v0);
}

TEST(Decimate, BadAndTrivialTargets) {
    TriMesh m = fixtures::icosphere(2);
    auto zero = decimate(m, {.target_faces = 0});
    ASSERT_FALSE(zero);
    EXPECT_EQ(zero.error().code, ErrorCode::InvalidInput);
    auto same = decimate(m, {.target_faces = 100000});
    ASSERT_TRUE(same);
    EXPECT_EQ(m.n_faces(), 320u);
    TriMesh empty;
    EXPECT_EQ(decimate(empty, {.target_faces = 10}).error().code, ErrorCode::InvalidInput);
    TriMesh tet = fixtures::tetrahedron();
    auto t = decimate(tet, {.target_faces = 1});  // no legal collapse on a tetrahedron
    ASSERT_TRUE(t);
    EXPECT_TRUE(analyze_mesh(tet).closed);
}

}  // namespace
}  // namespace crownprep::geo
