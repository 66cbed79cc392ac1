// The click-independent long axis (issue 9): from any origin on the occlusal half of the crown,
// within 1 degree of the sample's true axis, over seeds 1-10.

#include <gtest/gtest.h>

#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "geometry/axis/long_axis_iterative.h"
#include "fixtures/fixtures.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
           std::numbers::pi;
}

// Seeds 1, 5 and 9 by default (9: the seed where a cusp-tip click was 10-13 deg off); all of 1-10
// with CROWNPREP_FULL_SWEEPS=1 (the figures in the closing note: 90 origins).
TEST(LongAxisIterative, AnyOcclusalOriginGivesTheSameAxisOverSeeds) {
    std::vector<std::uint64_t> seeds = {1, 5, 9};
    if (std::getenv("CROWNPREP_FULL_SWEEPS")) seeds = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    double before_max = 0.0, before_sum = 0.0, after_max = 0.0, after_sum = 0.0;
    int n = 0, worst_iterations = 0;
    double spread_max = 0.0;
    std::mt19937 rng(11);
    for (std::uint64_t seed : seeds) {
        auto a = make_molar(molar_params_from_seed(seed));
        ASSERT_TRUE(a) << a.error().message;
        const Eigen::Vector3d dir = a->axis_direction.normalized();
        auto solver = IterativeLongAxis::create(a->tooth);
        ASSERT_TRUE(solver) << solver.error().message;
        const MeshArrays m = to_arrays(a->tooth);
        auto heat = HeatGeodesics::create(m);
        ASSERT_TRUE(heat);
        std::vector<Eigen::Vector3d> results;
        const TriangleBvh bvh(m);
        // The occlusal half: above the middle between the CEJ and the highest point.
        double cej = 0.0, top = -1e300;
        for (const auto& p : a->cej) cej += (p - a->axis_origin).dot(dir);
        cej /= static_cast<double>(a->cej.size());
        for (const auto& p : m.positions) top = std::max(top, (p - a->axis_origin).dot(dir));
        const double mid = 0.5 * (cej + top);
        std::vector<Eigen::Vector3d> upper;
        for (const auto& p : m.positions)
            if ((p - a->axis_origin).dot(dir) > mid) upper.push_back(p);
        ASSERT_GT(upper.size(), 100u);
        std::vector<Eigen::Vector3d> origins(a->landmarks.begin(), a->landmarks.end());
        // 1 mm off the first cusp tip, along the surface's tangent plane, back on the surface.
        const Eigen::Vector3d t = dir.unitOrthogonal();
        origins.push_back(bvh.closest_point(a->landmarks[0] + 1.0 * t)->point);
        std::uniform_int_distribution<std::size_t> pick(0, upper.size() - 1);
        for (int k = 0; k < 4; ++k) origins.push_back(upper[pick(rng)]);
        for (const auto& o : origins) {
            auto paper = long_axis_from_geodesics(*heat, m, o);
            ASSERT_TRUE(paper) << paper.error().message;
            auto r = solver->solve(o);
            ASSERT_TRUE(r) << "seed " << seed << ": " << r.error().message;
            const double b = angle_deg(paper->direction, dir),
                         e = angle_deg(r->axis.direction, dir);
            before_max = std::max(before_max, b);
            before_sum += b;
            after_max = std::max(after_max, e);
            after_sum += e;
            worst_iterations = std::max(worst_iterations, r->iterations);
            ++n;
            // The target: within 1 deg of the true axis from any occlusal origin.
            EXPECT_LT(e, 1.0) << "seed " << seed << " origin " << o.transpose();
            results.push_back(r->axis.direction);
            EXPECT_TRUE(r->converged) << "seed " << seed;
            EXPECT_EQ(r->origins.size(), static_cast<std::size_t>(r->iterations) + 1);
            EXPECT_LT(bvh.closest_point(r->origin)->distance, 1e-6);
        }
        double spread = 0.0;
        for (const auto& x : results)
            for (const auto& y : results) spread = std::max(spread, angle_deg(x, y));
        spread_max = std::max(spread_max, spread);
        EXPECT_LT(spread, 0.3) << "seed " << seed << ": the axis still depends on the pick";
    }
    std::printf(
        "[ axis ] %d origins over the seeds: one origin (paper) max %.2f mean %.2f deg; "
        "iterated max %.2f mean %.2f deg, spread between origins of one seed up to %.3f deg; at "
        "most %d "
        "iterations\n",
        n, before_max, before_sum / n, after_max, after_sum / n, spread_max, worst_iterations);
}

TEST(LongAxisIterative, BadInput) {
    TriMesh empty;
    auto e = IterativeLongAxis::create(empty);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().code, ErrorCode::InvalidInput);
    // A single facet or a 12-triangle cube is not a tooth: refused, not a meaningless line.
    auto cube = IterativeLongAxis::create(fixtures::cube(2.0));
    ASSERT_FALSE(cube);
    EXPECT_EQ(cube.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(cube.error().message.find("too few"), std::string::npos) << cube.error().message;
    auto a = make_molar(molar_params_from_seed(1));
    ASSERT_TRUE(a);
    auto s = IterativeLongAxis::create(a->tooth);
    ASSERT_TRUE(s);
    auto far = s->solve(Eigen::Vector3d(100.0, 0.0, 0.0));
    ASSERT_FALSE(far);
    EXPECT_EQ(far.error().code, ErrorCode::InvalidInput);
    auto nan = s->solve(Eigen::Vector3d(std::nan(""), 0.0, 0.0));
    ASSERT_FALSE(nan);
    EXPECT_EQ(nan.error().code, ErrorCode::InvalidInput);
    IterativeAxisOptions bad;
    bad.tolerance_rad = 0.0;
    auto b = IterativeLongAxis::create(a->tooth, bad);
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().code, ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep::geo
