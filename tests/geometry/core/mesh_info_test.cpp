#include <gtest/gtest.h>

#include <cmath>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"

namespace geo = crownprep::geo;
using namespace crownprep::fixtures;

TEST(MeshInfo, CubeOfEdgeTwo) {
    const auto info = geo::analyze_mesh(cube(2.0));
    EXPECT_EQ(info.vertices, 8u);
    EXPECT_EQ(info.faces, 12u);
    EXPECT_EQ(info.edges, 18u);
    EXPECT_NEAR(info.area_mm2, 24.0, 1e-12);
    ASSERT_TRUE(info.volume_mm3.has_value());
    EXPECT_NEAR(*info.volume_mm3, 8.0, 1e-12);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    EXPECT_EQ(info.euler_characteristic, 2);
    EXPECT_EQ(info.boundary_edges, 0u);
    EXPECT_EQ(info.boundary_loops, 0u);
    EXPECT_EQ(info.nonmanifold_vertices, 0u);
    EXPECT_EQ(info.degenerate_faces, 0u);
    EXPECT_NEAR(info.box.size().x(), 2.0, 1e-12);
    // 12 edges of length 2 and 6 diagonals of length 2·√2.
    EXPECT_NEAR(info.mean_edge_mm, (12 * 2.0 + 6 * 2.0 * std::sqrt(2.0)) / 18.0, 1e-12);
}

TEST(MeshInfo, IcosphereVolumeApproachesTheBall) {
    const auto info = geo::analyze_mesh(icosphere(4, 3.0));
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.euler_characteristic, 2);
    EXPECT_NEAR(*info.volume_mm3, 4.0 / 3.0 * M_PI * 27.0, 0.01 * 4.0 / 3.0 * M_PI * 27.0);
    EXPECT_NEAR(info.area_mm2, 4.0 * M_PI * 9.0, 0.01 * 4.0 * M_PI * 9.0);
}

TEST(MeshInfo, OpenCylinderHasTwoBoundaryLoops) {
    const auto info = geo::analyze_mesh(open_cylinder(4.0, 6.0, 32));
    EXPECT_FALSE(info.closed);
    EXPECT_FALSE(info.volume_mm3.has_value());
    EXPECT_EQ(info.boundary_loops, 2u);
    EXPECT_EQ(info.boundary_edges, 64u);
    EXPECT_EQ(info.components, 1u);
    EXPECT_EQ(info.euler_characteristic, 0);
}

TEST(MeshInfo, BowtieCountsTheNonManifoldVertex) {
    const auto info = geo::analyze_mesh(bowtie_nonmanifold());
    EXPECT_EQ(info.faces, 2u);
    EXPECT_EQ(info.nonmanifold_vertices, 1u);
    EXPECT_EQ(info.components, 2u);
    EXPECT_EQ(info.boundary_edges, 6u);
    EXPECT_EQ(info.boundary_loops, 1u);  // one figure-eight walk through the shared vertex
    EXPECT_EQ(info.euler_characteristic, 1);
}

TEST(MeshInfo, EmptyAndDegenerate) {
    const auto empty = geo::analyze_mesh(geo::TriMesh{});
    EXPECT_EQ(empty.faces, 0u);
    EXPECT_FALSE(empty.closed);
    EXPECT_TRUE(empty.box.empty());
    EXPECT_EQ(empty.mean_edge_mm, 0.0);

    geo::MeshArrays s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}};  // 0,1,2 collinear
    s.triangles = {{0, 1, 2}, {0, 3, 1}};
    auto m = geo::build_trimesh(s);
    ASSERT_TRUE(m);
    const auto info = geo::analyze_mesh(*m);
    EXPECT_EQ(info.degenerate_faces, 1u);
    EXPECT_NEAR(info.area_mm2, 0.5, 1e-12);
}
