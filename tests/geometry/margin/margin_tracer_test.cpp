#include "geometry/margin/margin_tracer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/margin/crown_fixture.h"
#include "geometry/margin/polyline_on_surface.h"
#include "geometry/margin/propose_margin.h"
#include "geometry/measure/curvature.h"

namespace crownprep::geo {
namespace {

using testing::crown_fixture;
using testing::polyline_deviation;

TEST(Curvature, SphereHasCurvatureOneOverRadius) {
    auto c = vertex_curvature(fixtures::icosphere(4, 5.0));
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_NEAR(c->mean.mean(), 0.2, 0.004);
    EXPECT_NEAR(c->k_min.mean(), 0.2, 0.01);
    EXPECT_NEAR(c->gaussian.mean(), 0.04, 0.002);
}

TEST(Curvature, CreaseIsStronglyNegative) {
    auto f = crown_fixture(0.1);
    auto c = vertex_curvature(f.mesh);
    ASSERT_TRUE(c);
    const MeshArrays a = to_arrays(f.mesh);
    double crease = 0, wall = 0;
    int nc = 0, nw = 0;
    for (std::size_t i = 0; i < a.num_vertices(); ++i) {
        const auto& p = a.positions[i];
        const double r = std::hypot(p.x(), p.y());
        const double w = f.wave * std::sin(2 * std::atan2(p.y(), p.x()));
        if (std::abs(r - f.radius) < 1e-6 && std::abs(p.z() - w) < 1e-6) crease += c->k_min[static_cast<Eigen::Index>(i)], ++nc;
        if (std::abs(r - f.radius) < 1e-6 && p.z() - w > 1.0 && p.z() - w < 2.0) wall += c->k_min[static_cast<Eigen::Index>(i)], ++nw;
    }
    ASSERT_GT(nc, 0);
    EXPECT_LT(crease / nc, -1.0);       // strongly concave
    EXPECT_GT(wall / nw, -0.3);         // the wall is (nearly) flat across
}

TEST(MarginTracer, TracesTheCreaseFromEightPicks) {
    auto f = crown_fixture(0.1);
    auto tracer = MarginTracer::create(f.mesh);
    ASSERT_TRUE(tracer) << tracer.error().message;
    std::vector<Eigen::Vector3d> picks;
    for (int k = 0; k < 8; ++k) {
        const double t = 2 * std::numbers::pi * k / 8 + 0.2;
        picks.push_back(f.margin_point(t) + Eigen::Vector3d(0, 0, 0.15));  // 0.15 mm up the wall
    }
    auto line = tracer->trace_closed(picks);
    ASSERT_TRUE(line) << line.error().message;
    const auto truth = f.true_margin();
    auto [mean_a, max_a] = polyline_deviation(line->points, truth);
    auto [mean_b, max_b] = polyline_deviation(truth, line->points);
    std::printf("[ crown fixture ] %zu points, length %.2f mm; traced->true mean %.4f max %.4f; true->traced mean %.4f max %.4f mm\n",
                line->points.size(), line->length_mm, mean_a, max_a, mean_b, max_b);
    EXPECT_LT(mean_a, 0.05);
    EXPECT_LT(mean_b, 0.05);
    EXPECT_LT(max_a, 0.2);
    EXPECT_NEAR(line->length_mm, closed_polyline_length(truth), 0.05 * closed_polyline_length(truth));
    // Every point on the surface.
    for (const auto& p : line->points) EXPECT_LT(tracer->bvh().closest_point(p)->distance, 1e-9);
    // Drag one pick along the margin: two sub-paths recomputed, same quality.
    picks[3] = f.margin_point(2 * std::numbers::pi * 3 / 8 + 0.35) + Eigen::Vector3d(0, 0, 0.1);
    auto moved = tracer->trace_closed(picks);
    ASSERT_TRUE(moved);
    EXPECT_LT(polyline_deviation(moved->points, truth).first, 0.05);
}

TEST(MarginTracer, PathFollowsTheCrease) {
    auto f = crown_fixture(0.1);
    auto tracer = MarginTracer::create(f.mesh);
    ASSERT_TRUE(tracer);
    auto p = tracer->path(f.margin_point(0.1), f.margin_point(1.0));
    ASSERT_TRUE(p) << p.error().message;
    EXPECT_LT(polyline_deviation(*p, f.true_margin()).second, 0.06);
}

TEST(MarginTracer, ErrorsNameTheProblem) {
    auto f = crown_fixture(0.2);
    auto tracer = MarginTracer::create(f.mesh);
    ASSERT_TRUE(tracer);
    auto two = tracer->trace_closed({f.margin_point(0), f.margin_point(1)});
    ASSERT_FALSE(two);
    EXPECT_EQ(two.error().code, ErrorCode::InvalidInput);
    auto far = tracer->trace_closed({f.margin_point(0), f.margin_point(2), Eigen::Vector3d(0, 0, 40)});
    ASSERT_FALSE(far);
    EXPECT_NE(far.error().message.find("pick 3"), std::string::npos) << far.error().message;
    // Picks out of order make the loop cross itself.
    std::vector<Eigen::Vector3d> star;
    for (int k : {0, 3, 6, 1, 4, 7, 2, 5}) star.push_back(f.margin_point(2 * std::numbers::pi * k / 8));
    auto crossed = tracer->trace_closed(star);
    ASSERT_FALSE(crossed);
    EXPECT_EQ(crossed.error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(MarginTracer::create(TriMesh{}).error().code, ErrorCode::InvalidInput);
}

TEST(MarginTracer, PicksOnDifferentPartsCannotClose) {
    // Two spheres side by side in one mesh.
    MeshArrays a = to_arrays(fixtures::icosphere(2, 1.0));
    MeshArrays b = a;
    const auto off = static_cast<std::uint32_t>(a.positions.size());
    for (auto& p : b.positions) a.positions.push_back(p + Eigen::Vector3d(5, 0, 0));
    for (auto t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    auto tracer = MarginTracer::create(*build_trimesh(a));
    ASSERT_TRUE(tracer);
    auto r = tracer->trace_closed({{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {4, 0, 0}, {0, -1, 0}});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("pick 3 and pick 4 are on different parts"), std::string::npos)
        << r.error().message;
}

TEST(ProposeMargin, FindsTheCreaseFromAHint) {
    auto f = crown_fixture(0.1);
    auto loop = propose_margin(f.mesh, f.top());
    ASSERT_TRUE(loop) << loop.error().message;
    auto [mean, mx] = polyline_deviation(*loop, f.true_margin());
    std::printf("[ propose on crown fixture ] mean %.4f max %.4f mm\n", mean, mx);
    EXPECT_LT(mean, 0.1);
    EXPECT_EQ(propose_margin(f.mesh, {0, 0, 50}).error().code, ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep::geo
