// The scan conversion the voxelizer and the laser's dexel model share
// (geometry/volume/triangle_columns.h): columns on shared edges and vertices counted once, the
// height interpolated exactly on a plane, edge-on and non-finite triangles hit nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "geometry/volume/triangle_columns.h"

namespace crownprep {
namespace {

using geo::for_each_triangle_column;

TEST(TriangleColumns, SquareOfTwoTrianglesCountsEveryColumnOnceWithThePlanesHeight) {
    // The square [1, 5]² split along its diagonal, corners and diagonal on column lines, on the
    // plane z = 0.5 x - 0.25 y + 3; both windings.
    const auto z = [](double x, double y) { return 0.5 * x - 0.25 * y + 3; };
    const Eigen::Vector3d a(1, 1, z(1, 1)), b(5, 1, z(5, 1)), c(5, 5, z(5, 5)), d(1, 5, z(1, 5));
    std::map<std::pair<int, int>, int> hits;
    double worst = 0;
    const auto hit = [&](int i, int j, double h) {
        ++hits[{i, j}];
        worst = std::max(worst, std::abs(h - z(i, j)));
    };
    for_each_triangle_column(a, b, c, 8, 8, hit);
    for_each_triangle_column(a, d, c, 8, 8, hit);  // the other winding
    // The square's columns in its interior are hit once; on its boundary the tie-break gives
    // each edge to one side, so of the closed square's 5x5 lattice points the interior 3x3 and
    // exactly one of each pair of opposite edges (without one end) are counted.
    int interior = 0;
    for (const auto& [ij, n] : hits) {
        EXPECT_EQ(n, 1) << ij.first << ", " << ij.second;
        if (ij.first > 1 && ij.first < 5 && ij.second > 1 && ij.second < 5) ++interior;
    }
    EXPECT_EQ(interior, 9);
    EXPECT_EQ(hits.size(), 16u);  // a 4x4 tile of the lattice: translates tile the plane
    EXPECT_LT(worst, 1e-12);
}

TEST(TriangleColumns, ClosedFanCountsEveryColumnAnEvenNumberOfTimes) {
    // A closed double pyramid (top and bottom fans over a square) with its apex, its corners and
    // its edges on column lines: every column crosses the surface 0 or 2 times.
    const Eigen::Vector3d top(3, 3, 2), bottom(3, 3, -2);
    const Eigen::Vector3d ring[4] = {{1, 3, 0}, {3, 1, 0}, {5, 3, 0}, {3, 5, 0}};
    std::map<std::pair<int, int>, int> hits;
    for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d& p = ring[k];
        const Eigen::Vector3d& q = ring[(k + 1) % 4];
        const auto hit = [&](int i, int j, double) { ++hits[{i, j}]; };
        for_each_triangle_column(top, p, q, 7, 7, hit);
        for_each_triangle_column(bottom, q, p, 7, 7, hit);
    }
    for (const auto& [ij, n] : hits) EXPECT_EQ(n % 2, 0) << ij.first << ", " << ij.second;
    EXPECT_EQ(hits.count({3, 3}), 1u);  // through both apexes
    EXPECT_EQ(hits.at({3, 3}), 2);
}

TEST(TriangleColumns, EdgeOnAndNonFiniteTrianglesHitNothing) {
    int n = 0;
    const auto hit = [&](int, int, double) { ++n; };
    for_each_triangle_column({0, 0, 0}, {4, 4, 1}, {2, 2, 5}, 8, 8, hit);  // projects to a line
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for_each_triangle_column({nan, 0, 0}, {4, 0, 1}, {0, 4, 5}, 8, 8, hit);
    for_each_triangle_column({-10, -10, 0}, {-8, -10, 1}, {-10, -8, 5}, 8, 8, hit);  // off grid
    EXPECT_EQ(n, 0);
}

}  // namespace
}  // namespace crownprep
