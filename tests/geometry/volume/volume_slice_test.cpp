#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

#include "geometry/core/primitives.h"
#include "geometry/volume/volume_slice.h"

namespace crownprep::geo {
namespace {

Volume ramp_volume() {
    VoxelGrid g;
    g.dims = {5, 4, 3};
    g.spacing_mm = {0.5, 0.25, 1.0};
    g.origin_mm = {10, 20, 30};
    auto v = make_volume(g, 0);
    EXPECT_TRUE(v.has_value());
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 4; ++j)
            for (int i = 0; i < 5; ++i)
                v->at(i, j, k) = static_cast<std::int16_t>(100 * k + 10 * j + i);
    return *v;
}

TEST(VolumeSlice, EachAxisHoldsItsVoxelsInImageOrder) {
    const Volume v = ramp_volume();
    const SliceImage axial = extract_slice(v, SliceAxis::Axial, 2);
    ASSERT_EQ(axial.width, 5);
    ASSERT_EQ(axial.height, 4);
    EXPECT_EQ(axial.hu[3 * 5 + 4], v.at(4, 3, 2));
    EXPECT_DOUBLE_EQ(axial.pixel_mm_v, 0.25);
    const SliceImage coronal = extract_slice(v, SliceAxis::Coronal, 1);
    ASSERT_EQ(coronal.width, 5);
    ASSERT_EQ(coronal.height, 3);
    EXPECT_EQ(coronal.hu[2 * 5 + 3], v.at(3, 1, 2));
    const SliceImage sagittal = extract_slice(v, SliceAxis::Sagittal, 4);
    ASSERT_EQ(sagittal.width, 4);
    ASSERT_EQ(sagittal.height, 3);
    EXPECT_EQ(sagittal.hu[1 * 4 + 2], v.at(4, 2, 1));
    // Out-of-range indices clamp rather than read outside the volume.
    EXPECT_EQ(extract_slice(v, SliceAxis::Axial, 99).hu[0], v.at(0, 0, 2));
    EXPECT_EQ(extract_slice(v, SliceAxis::Axial, -5).hu[0], v.at(0, 0, 0));
}

TEST(VolumeSlice, CornersSitOnTheOuterVoxelEdges) {
    const Volume v = ramp_volume();
    const auto c = slice_corners(v.grid(), SliceAxis::Axial, 1);
    EXPECT_TRUE(c[0].isApprox(Eigen::Vector3d(10 - 0.25, 20 - 0.125, 31), 1e-12));
    EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(10 + 4.5 * 0.5, 20 + 3.5 * 0.25, 31), 1e-12));
}

TEST(VolumeSlice, SphereContourIsACircleOfTheRightRadius) {
    VoxelGrid g;
    g.dims = {40, 40, 40};
    g.spacing_mm = {0.25, 0.25, 0.25};
    g.origin_mm = {-5, -5, -5};
    // A rotated grid: the contour must follow the grid, not the patient axes.
    g.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    const MeshArrays sphere = make_icosphere(5, 3.0);
    // Sphere centre at the grid's voxel (20, 20, 20).
    Eigen::Isometry3d place = Eigen::Isometry3d::Identity();
    place.translation() = g.voxel_to_patient(Eigen::Vector3d(20, 20, 20));
    const auto voxels = to_voxel_coordinates(sphere, place, g);
    for (SliceAxis axis : {SliceAxis::Axial, SliceAxis::Coronal, SliceAxis::Sagittal}) {
        const auto segments = slice_contour(voxels, sphere.triangles, axis, 24);  // 1 mm off centre
        ASSERT_GT(segments.size(), 100u);
        ASSERT_EQ(segments.size() % 2, 0u);
        const double expected_px = std::sqrt(3.0 * 3.0 - 1.0) / 0.25;
        for (const auto& p : segments)
            EXPECT_NEAR((p - Eigen::Vector2f(20, 20)).norm(), expected_px, 0.05);
    }
    // A plane beyond the sphere leaves nothing.
    EXPECT_TRUE(slice_contour(voxels, sphere.triangles, SliceAxis::Axial, 35).empty());
}

}  // namespace
}  // namespace crownprep::geo
