#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh.h"

namespace geo = crownprep::geo;
using namespace crownprep::fixtures;

TEST(BuildTriMesh, CubeIsClosedWithTwelveFaces) {
    auto m = cube(2.0);
    EXPECT_EQ(m.n_vertices(), 8u);
    EXPECT_EQ(m.n_faces(), 12u);
    for (auto e : m.edges()) EXPECT_FALSE(m.is_boundary(e));
    auto box = geo::bounding_box(m);
    EXPECT_NEAR(box.size().x(), 2.0, 1e-12);
}

TEST(BuildTriMesh, IndexOutOfRangeNamesTheFace) {
    geo::MeshArrays s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    s.triangles = {{0, 1, 2}, {0, 1, 7}};
    auto r = geo::build_trimesh(s);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("face 1"), std::string::npos);
}

TEST(BuildTriMesh, NanCoordinateIsAnError) {
    geo::MeshArrays s;
    s.positions = {{0, 0, 0}, {1, std::nan(""), 0}, {0, 1, 0}};
    s.triangles = {{0, 1, 2}};
    auto r = geo::build_trimesh(s);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("vertex 1"), std::string::npos);
}

TEST(BuildTriMesh, DegenerateAndNonManifoldFacesAreCountedAndReported) {
    geo::MeshArrays s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};
    // Three faces on edge 0-1 (complex edge) plus one degenerate face.
    s.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {2, 2, 3}};
    geo::Report report;
    geo::MeshBuildStats stats;
    auto r = geo::build_trimesh(s, &report, &stats);
    ASSERT_TRUE(r);
    EXPECT_EQ(stats.degenerate_faces_dropped, 1u);
    EXPECT_EQ(stats.nonmanifold_faces_dropped, 1u);
    EXPECT_EQ(r->n_faces(), 2u);
    EXPECT_EQ(report.warnings.size(), 2u);
}

// Several threads refusing faces at once (the study reads its real crowns in parallel): each
// counts its own, nothing reaches stderr, nothing crashes. The first omerr() call, which OpenMesh
// makes without a lock, once crashed here; it is made before main() now.
TEST(BuildTriMesh, ThreadsBuildingNonManifoldMeshesAtOnceCountTheirOwnRefusals) {
    geo::MeshArrays s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};
    s.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    testing::internal::CaptureStderr();
    std::vector<std::size_t> dropped(4, 0);
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < dropped.size(); ++t)
        threads.emplace_back([&, t] {
            for (int k = 0; k < 200; ++k) {
                geo::MeshBuildStats stats;
                if (geo::build_trimesh(s, nullptr, &stats))
                    dropped[t] += stats.nonmanifold_faces_dropped;
            }
        });
    for (auto& th : threads) th.join();
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    for (std::size_t d : dropped) EXPECT_EQ(d, 200u);
}

TEST(ToArrays, RoundTripsIcosphere) {
    auto m = icosphere(2, 3.0);
    auto soup = geo::to_arrays(m);
    EXPECT_EQ(soup.num_triangles(), 320u);
    auto back = geo::build_trimesh(soup);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->n_faces(), 320u);
    for (auto& p : soup.positions) EXPECT_NEAR(p.norm(), 3.0, 1e-12);
}
