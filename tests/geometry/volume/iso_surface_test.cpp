#include "geometry/volume/iso_surface.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "geometry/core/mesh_info.h"

namespace crownprep::geo {
namespace {

/// 64^3 grid, 0.25 mm voxels, rotated, with HU = 2000 - 100 * r(mm) about `centre_vox`.
Volume radial_volume(const Eigen::Vector3d& centre_vox, bool left_handed = false, int n = 64) {
    VoxelGrid g;
    g.dims = {n, n, n};
    g.spacing_mm = Eigen::Vector3d(0.25, 0.25, 0.25);
    g.origin_mm = Eigen::Vector3d(-3.0, 12.0, 40.0);
    g.direction = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    if (left_handed) g.direction.col(2) *= -1.0;
    auto v = make_volume(g, 0);
    EXPECT_TRUE(v);
    const Eigen::Vector3d c = g.voxel_to_patient(centre_vox);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const double r = (g.voxel_to_patient(Eigen::Vector3d(i, j, k)) - c).norm();
                v->at(i, j, k) = std::int16_t(std::lround(2000.0 - 100.0 * r));
            }
    return std::move(*v);
}

struct Checked {
    TriMesh mesh;
    MeshInfo info;
    MeshBuildStats stats;
};

Checked build(const MeshArrays& soup) {
    Checked c;
    auto m = build_trimesh(soup, nullptr, &c.stats);
    EXPECT_TRUE(m) << m.error().message;
    if (m) c.mesh = std::move(*m);
    c.info = analyze_mesh(c.mesh);
    return c;
}

TEST(IsoSurface, RotatedSphereIsClosedAccurateAndOutward) {
    const Volume vol = radial_volume({31.3, 32.1, 31.7});
    const Eigen::Vector3d c = vol.voxel_to_patient({31.3, 32.1, 31.7});
    auto soup = extract_iso_surface(vol, 1500.0);  // r = 5 mm
    ASSERT_TRUE(soup) << soup.error().message;
    ASSERT_GT(soup->num_triangles(), 1000u);
    const Checked m = build(*soup);
    EXPECT_EQ(m.stats.nonmanifold_faces_dropped, 0u);
    EXPECT_EQ(m.stats.degenerate_faces_dropped, 0u);
    EXPECT_TRUE(m.info.closed);
    EXPECT_EQ(m.info.components, 1u);
    EXPECT_EQ(m.info.nonmanifold_vertices, 0u);
    EXPECT_EQ(m.info.euler_characteristic, 2);
    double worst = 0;
    for (const auto& p : soup->positions) worst = std::max(worst, std::abs((p - c).norm() - 5.0));
    EXPECT_LT(worst, 0.01);
    ASSERT_TRUE(m.info.volume_mm3);
    const double exact = 4.0 / 3.0 * M_PI * 125.0;
    EXPECT_NEAR(*m.info.volume_mm3, exact, 0.01 * exact);
    int inward = 0;
    for (const auto& t : soup->triangles) {
        const Eigen::Vector3d a = soup->positions[t[0]], b = soup->positions[t[1]], d = soup->positions[t[2]];
        if ((b - a).cross(d - a).dot((a + b + d) / 3.0 - c) <= 0) ++inward;
    }
    EXPECT_EQ(inward, 0);
}

TEST(IsoSurface, LeftHandedDirectionStillOutward) {
    const Volume vol = radial_volume({32, 32, 32}, /*left_handed=*/true);
    auto soup = extract_iso_surface(vol, 1600.0);
    ASSERT_TRUE(soup);
    const Checked m = build(*soup);
    EXPECT_TRUE(m.info.closed);
    ASSERT_TRUE(m.info.volume_mm3);
    EXPECT_NEAR(*m.info.volume_mm3, 4.0 / 3.0 * M_PI * 64.0, 0.01 * 4.0 / 3.0 * M_PI * 64.0);
}

TEST(IsoSurface, SurfaceTouchingTheBorderIsCappedWhenAsked) {
    const Volume vol = radial_volume({2.0, 30.0, 61.0});  // sphere cut by the i = 0 and k = 63 faces
    auto closed = extract_iso_surface(vol, 1500.0);
    ASSERT_TRUE(closed);
    const Checked a = build(*closed);
    EXPECT_TRUE(a.info.closed);
    EXPECT_EQ(a.info.nonmanifold_vertices, 0u);
    EXPECT_EQ(a.stats.nonmanifold_faces_dropped, 0u);
    EXPECT_GT(*a.info.volume_mm3, 0.0);

    auto open = extract_iso_surface(vol, 1500.0, {.close_at_border = false});
    ASSERT_TRUE(open);
    const Checked b = build(*open);
    EXPECT_FALSE(b.info.closed);
    EXPECT_GE(b.info.boundary_loops, 1u);
}

TEST(IsoSurface, RandomNoiseGivesAClosedManifold) {
    // Every ambiguous configuration occurs many times in white noise: a table whose neighbouring
    // cells disagree would leave boundary edges or non-manifold vertices here.
    VoxelGrid g;
    g.dims = {41, 37, 33};
    g.spacing_mm = {0.3, 0.2, 0.5};
    auto vol = make_volume(g, 0);
    ASSERT_TRUE(vol);
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> d(-100, 100);
    for (auto& v : vol->hu) v = std::int16_t(d(rng));
    auto soup = extract_iso_surface(*vol, 0.5);
    ASSERT_TRUE(soup);
    const Checked m = build(*soup);
    EXPECT_EQ(m.stats.nonmanifold_faces_dropped, 0u);
    EXPECT_EQ(m.stats.degenerate_faces_dropped, 0u);
    EXPECT_TRUE(m.info.closed);
    EXPECT_EQ(m.info.nonmanifold_vertices, 0u);
    EXPECT_EQ(m.info.degenerate_faces, 0u);
    EXPECT_GT(*m.info.volume_mm3, 0.0);
    // Values equal to the iso count as inside: an integer iso hits them exactly, still no zero-area face.
    auto exact = extract_iso_surface(*vol, 0.0);
    ASSERT_TRUE(exact);
    const Checked e = build(*exact);
    EXPECT_TRUE(e.info.closed);
    EXPECT_EQ(e.stats.nonmanifold_faces_dropped, 0u);
    EXPECT_EQ(e.info.degenerate_faces, 0u);
}

TEST(IsoSurface, ThreadCountDoesNotChangeTheResult) {
    VoxelGrid g;
    g.dims = {130, 120, 110};  // above the single-thread size limit
    auto vol = make_volume(g, 0);
    ASSERT_TRUE(vol);
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> d(-50, 50);
    for (auto& v : vol->hu) v = std::int16_t(d(rng));
    auto one = extract_iso_surface(*vol, 10.0, {.threads = 1});
    auto two = extract_iso_surface(*vol, 10.0, {.threads = 2});
    auto three = extract_iso_surface(*vol, 10.0, {.threads = 3});
    ASSERT_TRUE(one && two && three);
    EXPECT_EQ(one->triangles, two->triangles);
    EXPECT_EQ(one->triangles, three->triangles);
    EXPECT_EQ(one->positions, two->positions);
}

TEST(IsoSurface, FloatAndMaskFields) {
    VoxelGrid g;
    g.dims = {10, 12, 14};
    std::vector<std::uint8_t> mask(g.num_voxels(), 0);
    for (int k = 3; k < 9; ++k)
        for (int j = 2; j < 7; ++j)
            for (int i = 4; i < 8; ++i) mask[g.index(i, j, k)] = 1;
    auto m = extract_iso_surface(g, std::span<const std::uint8_t>(mask), 0.5);
    ASSERT_TRUE(m);
    const Checked a = build(*m);
    EXPECT_TRUE(a.info.closed);
    EXPECT_EQ(a.info.euler_characteristic, 2);
    // A 4x5x6 block of ones in zeros at iso 0.5: faces half a voxel out, corners chamfered.
    EXPECT_GT(*a.info.volume_mm3, 3.0 * 4.0 * 5.0);
    EXPECT_LT(*a.info.volume_mm3, 5.0 * 6.0 * 7.0);

    std::vector<float> f(mask.begin(), mask.end());
    auto mf = extract_iso_surface(g, std::span<const float>(f), 0.5);
    ASSERT_TRUE(mf);
    EXPECT_EQ(mf->triangles, m->triangles);
}

TEST(IsoSurface, BadInputIsAnError) {
    Volume empty;
    auto a = extract_iso_surface(empty, 1200.0);
    ASSERT_FALSE(a);
    EXPECT_EQ(a.error().code, ErrorCode::InvalidInput);

    const Volume vol = radial_volume({32, 32, 32}, false, 16);
    auto b = extract_iso_surface(vol, std::nan(""));
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().code, ErrorCode::InvalidInput);

    VoxelGrid g;
    g.dims = {4, 4, 4};
    std::vector<float> few(10, 0.f);
    auto c = extract_iso_surface(g, std::span<const float>(few), 0.5);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, ErrorCode::InvalidInput);

    std::atomic<bool> cancel{true};
    auto d = extract_iso_surface(vol, 1500.0, {}, Progress{{}, &cancel});
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, ErrorCode::Cancelled);
}

TEST(IsoSurface, DegenerateInputsDoNotCrash) {
    VoxelGrid g;
    g.dims = {1, 1, 1};
    std::vector<float> one{5.f};
    auto a = extract_iso_surface(g, std::span<const float>(one), 1.0);
    ASSERT_TRUE(a);
    EXPECT_EQ(build(*a).info.closed, true);  // a single inside voxel, capped: an octahedron
    auto b = extract_iso_surface(g, std::span<const float>(one), 1.0, {.close_at_border = false});
    ASSERT_TRUE(b);
    EXPECT_EQ(b->num_triangles(), 0u);
    auto c = extract_iso_surface(g, std::span<const float>(one), 10.0);  // nothing inside
    ASSERT_TRUE(c);
    EXPECT_EQ(c->num_triangles(), 0u);
}

}  // namespace
}  // namespace crownprep::geo
