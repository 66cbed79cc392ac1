#include "geometry/axis/long_axis.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fixtures/fixtures.h"

namespace crownprep::geo {
namespace {

TEST(LongAxis, TiltedEllipsoidAxisIsRecovered) {
    MeshArrays a = to_arrays(fixtures::icosphere(4, 1.0));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0.4, 0).normalized()).toRotationMatrix();
    const Eigen::Vector3d shift(1.0, -2.0, 0.5);
    for (auto& p : a.positions) p = R * Eigen::Vector3d(3.5 * p.x(), 4.5 * p.y(), 9.0 * p.z()) + shift;
    const TriMesh tooth = *build_trimesh(a);
    const Eigen::Vector3d axis = R * Eigen::Vector3d::UnitZ();
    auto r = long_axis_from_geodesics(tooth, shift + 9.0 * axis, {});
    ASSERT_TRUE(r) << r.error().message;
    const double angle = std::acos(std::clamp(r->direction.dot(axis), -1.0, 1.0));
    const Eigen::Vector3d v = shift - r->origin;
    const double offset = (v - v.dot(r->direction) * r->direction).norm();
    std::printf("[ ellipsoid ] axis angle %.4f deg, offset %.4f mm, %zu layers\n", angle * 180 / std::numbers::pi,
                offset, r->layer_centres.size());
    EXPECT_LT(angle, 0.5 * std::numbers::pi / 180);
    EXPECT_LT(offset, 0.05);
    EXPECT_EQ(r->layer_centres.size(), 10u);
    EXPECT_GT(r->direction.dot(axis), 0.0);  // directed occlusally (towards the origin pick)
}

TEST(LongAxis, BadInput) {
    EXPECT_EQ(long_axis_from_geodesics(TriMesh{}, {0, 0, 0}).error().code, ErrorCode::InvalidInput);
    AxisOptions one;
    one.layers = 1;
    const TriMesh s = fixtures::icosphere(2, 1.0);
    EXPECT_EQ(long_axis_from_geodesics(s, {0, 0, 1}, one).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(long_axis_from_geodesics(s, {0, 0, 30}).error().code, ErrorCode::InvalidInput);
}

TEST(ShoulderAxis, TiltedWavyLoopGivesItsPlaneNormal) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
    const Eigen::Vector3d c(2, 3, 4);
    std::vector<Eigen::Vector3d> loop;
    for (int i = 0; i < 360; ++i) {
        const double t = 2 * std::numbers::pi * i / 360;
        // Symmetric wave (sin 2t) keeps the best-fit plane normal at R·z.
        loop.push_back(c + R * Eigen::Vector3d(5 * std::cos(t), 4 * std::sin(t), 0.5 * std::sin(2 * t)));
    }
    auto axis = axis_from_shoulder_margin(loop, c + R * Eigen::Vector3d(0, 0, -10));  // hint below
    ASSERT_TRUE(axis) << axis.error().message;
    EXPECT_NEAR(axis->direction.dot(R * Eigen::Vector3d(0, 0, -1)), 1.0, 1e-12);
    EXPECT_NEAR((axis->origin - c).norm(), 0.0, 1e-9);
    EXPECT_FALSE(axis_from_shoulder_margin({{0, 0, 0}, {1, 0, 0}}));
    EXPECT_FALSE(axis_from_shoulder_margin({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}));
}

}  // namespace
}  // namespace crownprep::geo
