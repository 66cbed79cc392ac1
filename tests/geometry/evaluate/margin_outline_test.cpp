// MarginOutline's corner measure on simple loops with known turns.
#include "geometry/evaluate/margin_outline.h"

#include <gtest/gtest.h>

#include <numbers>

namespace crownprep::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// An L-shaped loop in the plane z = 0, counter-clockwise seen from +z, densely sampled: five
// convex corners of 90° and one concave one at (2, 2).
std::vector<Eigen::Vector3d> l_shape(bool clockwise) {
    const std::vector<Eigen::Vector2d> corners{{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}};
    std::vector<Eigen::Vector3d> loop;
    for (std::size_t i = 0; i < corners.size(); ++i) {
        const Eigen::Vector2d a = corners[i], b = corners[(i + 1) % corners.size()];
        for (int k = 0; k < 40; ++k) {
            const Eigen::Vector2d p = a + (b - a) * (k / 40.0);
            loop.emplace_back(p.x() - 1.5, p.y() - 1.5, 0.0);
        }
    }
    if (clockwise) std::reverse(loop.begin(), loop.end());
    return loop;
}

TEST(MarginOutline, TurnIsSignedConvexPositiveConcaveNegative) {
    const Axis axis{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()};
    for (bool clockwise : {false, true}) {
        const MarginOutline outline(l_shape(clockwise), axis, Eigen::Vector3d::UnitX());
        // Towards (4, 0) - (1.5, 1.5): the convex corner; towards (2, 2): the concave one.
        const auto convex = outline.at_angle(std::atan2(-1.5, 2.5));
        const auto concave = outline.at_angle(45.0 * kDeg);
        const auto side = outline.at_angle(180.0 * kDeg);  // the middle of the left side
        ASSERT_TRUE(convex && concave && side);
        EXPECT_NEAR(outline.turn_rad(convex->arc_mm, 0.5), 90.0 * kDeg, 1.0 * kDeg) << clockwise;
        EXPECT_NEAR(outline.turn_rad(concave->arc_mm, 0.5), -90.0 * kDeg, 1.0 * kDeg) << clockwise;
        EXPECT_NEAR(outline.turn_rad(side->arc_mm, 0.5), 0.0, 1e-9) << clockwise;
    }
}

}  // namespace
}  // namespace crownprep::geo
