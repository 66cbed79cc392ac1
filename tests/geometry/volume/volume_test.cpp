#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "geometry/volume/distance_transform.h"
#include "geometry/volume/volume.h"

namespace geo = crownprep::geo;

namespace {
geo::VoxelGrid rotated_grid() {
    geo::VoxelGrid g;
    g.dims = {6, 5, 4};
    g.spacing_mm = Eigen::Vector3d(0.4, 0.5, 1.25);
    g.origin_mm = Eigen::Vector3d(-12.5, 3.0, 40.0);
    g.direction = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    return g;
}
}  // namespace

TEST(Volume, IndexIsIFastestThenJThenK) {
    auto v = geo::make_volume(rotated_grid());
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->num_voxels(), 120u);
    EXPECT_EQ(v->index(0, 0, 0), 0u);
    EXPECT_EQ(v->index(1, 0, 0), 1u);
    EXPECT_EQ(v->index(0, 1, 0), 6u);
    EXPECT_EQ(v->index(0, 0, 1), 30u);
    EXPECT_EQ(v->index(5, 4, 3), 119u);
    v->at(2, 3, 1) = 77;
    EXPECT_EQ(v->hu[2 + 6 * (3 + 5 * 1)], 77);
    EXPECT_TRUE(v->contains(5, 4, 3));
    EXPECT_FALSE(v->contains(6, 0, 0));
    EXPECT_FALSE(v->contains(0, -1, 0));
}

TEST(Volume, VoxelPatientRoundTrip) {
    const geo::VoxelGrid g = rotated_grid();
    EXPECT_TRUE(g.voxel_to_patient(Eigen::Vector3d::Zero()).isApprox(g.origin_mm));
    const Eigen::Vector3d step = g.voxel_to_patient(Eigen::Vector3d(0, 0, 1)) - g.origin_mm;
    EXPECT_NEAR(step.norm(), 1.25, 1e-12);
    EXPECT_TRUE(step.normalized().isApprox(g.direction.col(2), 1e-12));
    for (const Eigen::Vector3d& ijk : {Eigen::Vector3d(1.5, 2.25, -0.5), Eigen::Vector3d(5, 4, 3), Eigen::Vector3d(-3, 7, 11)}) {
        const Eigen::Vector3d p = g.voxel_to_patient(ijk);
        EXPECT_LT((g.patient_to_voxel(p) - ijk).norm(), 1e-12);
    }
    const Eigen::Matrix4d m = g.voxel_to_patient_matrix();
    const Eigen::Vector4d h = m * Eigen::Vector4d(1, 2, 3, 1);
    EXPECT_LT((h.head<3>() - g.voxel_to_patient(Eigen::Vector3d(1, 2, 3))).norm(), 1e-12);
}

TEST(Volume, TrilinearSampleIsExactForLinearField) {
    auto v = geo::make_volume(rotated_grid());
    ASSERT_TRUE(v);
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 5; ++j)
            for (int i = 0; i < 6; ++i) v->at(i, j, k) = std::int16_t(10 * i - 7 * j + 100 * k);
    const Eigen::Vector3d ijk(2.3, 1.6, 2.5);
    EXPECT_NEAR(v->sample_hu(v->voxel_to_patient(ijk)), 10 * 2.3 - 7 * 1.6 + 100 * 2.5, 1e-9);
    EXPECT_NEAR(v->sample_hu(v->voxel_to_patient(Eigen::Vector3d(3, 2, 1))), 30 - 14 + 100, 1e-9);
    // Far outside: the outside value.
    EXPECT_EQ(v->sample_hu(Eigen::Vector3d(1e6, 0, 0), -1000), -1000);
    // Half a voxel past the border: halfway to the outside value.
    EXPECT_NEAR(v->sample_hu(v->voxel_to_patient(Eigen::Vector3d(-0.5, 0, 0)), 0.0), 0.5 * 0, 1e-9);
    EXPECT_NEAR(v->sample_hu(v->voxel_to_patient(Eigen::Vector3d(5.5, 0, 0)), 0.0), 0.5 * 50, 1e-9);
}

TEST(Volume, ValidationRejectsBadGrids) {
    geo::VoxelGrid g = rotated_grid();
    g.dims = {0, 5, 4};
    EXPECT_EQ(geo::validate_grid(g).error().code, geo::ErrorCode::InvalidInput);
    g = rotated_grid();
    g.spacing_mm.y() = -1;
    EXPECT_FALSE(geo::validate_grid(g));
    g.spacing_mm.y() = std::nan("");
    EXPECT_FALSE(geo::validate_grid(g));
    g = rotated_grid();
    g.dims = {65536, 65536, 2};  // 2^33 voxels
    auto r = geo::validate_grid(g);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("exceeds"), std::string::npos);
    g = rotated_grid();
    g.direction.col(2) = g.direction.col(0);
    EXPECT_FALSE(geo::validate_grid(g));
    auto v = geo::make_volume(rotated_grid());
    ASSERT_TRUE(v);
    v->hu.pop_back();
    EXPECT_FALSE(geo::validate_volume(*v));
}

TEST(DistanceTransform, MatchesBruteForceAnisotropic) {
    const std::array<int, 3> dims{9, 7, 5};
    const Eigen::Vector3d s(0.5, 0.8, 1.3);
    std::vector<std::uint8_t> mask(9 * 7 * 5, 0);
    mask[1 + 9 * (2 + 7 * 1)] = 1;
    mask[7 + 9 * (6 + 7 * 4)] = 1;
    mask[4 + 9 * (3 + 7 * 2)] = 1;
    auto d2 = geo::squared_distance_transform(mask, dims, s);
    ASSERT_TRUE(d2) << d2.error().message;
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 7; ++j)
            for (int i = 0; i < 9; ++i) {
                double best = 1e300;
                for (int c = 0; c < 5; ++c)
                    for (int b = 0; b < 7; ++b)
                        for (int a = 0; a < 9; ++a)
                            if (mask[a + 9 * (b + 7 * c)])
                                best = std::min(best, Eigen::Vector3d((i - a) * s.x(), (j - b) * s.y(), (k - c) * s.z()).squaredNorm());
                EXPECT_NEAR((*d2)[i + 9 * (j + 7 * k)], best, 1e-9) << i << "," << j << "," << k;
            }
}

TEST(DistanceTransform, EmptyMaskIsInfiniteAndBadSizeIsAnError) {
    auto d2 = geo::squared_distance_transform(std::vector<std::uint8_t>(8, 0), {2, 2, 2}, Eigen::Vector3d::Ones());
    ASSERT_TRUE(d2);
    EXPECT_TRUE(std::isinf((*d2)[3]));
    auto bad = geo::squared_distance_transform(std::vector<std::uint8_t>(7, 0), {2, 2, 2}, Eigen::Vector3d::Ones());
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, geo::ErrorCode::InvalidInput);
}
