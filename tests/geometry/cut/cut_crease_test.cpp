// Regression tests for cutting along a loop that runs on a sharp crease, as a traced margin does
// where the crown meets the gingiva. Sample seed 3 failed with "the loop touches or crosses
// itself": at a crease vertex the walk between two loop points crossed back into the face it had
// just crossed and zigzagged towards a vertex in ever smaller splits, and a walk that then went in
// circles returned a vertex far from its target, leaving every later walk off the loop. A loop
// zigzagging across a crease also failed: its closing walk reached the start through the first
// walk's second vertex, and the loop erasure kept that spike instead of the loop.
// A loop just inside the surface below a convex edge (a margin traced on the scan, cut on the
// fused tooth) left spikes: a walk aiming at a point below a convex vertex overshot it along a long
// edge, and the fallback went on from the overshoot (sample seed 3: 0.26 mm out and back, and the
// preparation refused the margin as not star-shaped about the axis).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "geometry/core/mesh_info.h"
#include "geometry/cut/cut_along_polyline.h"
#include "geometry/margin/crown_fixture.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/sample/molar.h"

namespace crownprep::geo {
namespace {

/// The surface of revolution about +z through `profile` ((r, z) rings, `n` vertices each, odd
/// rings half a step ahead), closed by a fan to `apex`. `shift(i, j)` moves ring i's vertex j
/// along its ring, in steps.
template <class Shift>
TriMesh revolved(const std::vector<Eigen::Vector2d>& profile, int n, const Eigen::Vector3d& apex,
                 Shift&& shift) {
    MeshArrays a;
    for (std::size_t i = 0; i < profile.size(); ++i)
        for (int j = 0; j < n; ++j) {
            const double t =
                2 * std::numbers::pi * (j + 0.5 * static_cast<double>(i % 2) + shift(i, j)) / n;
            a.positions.emplace_back(profile[i].x() * std::cos(t), profile[i].x() * std::sin(t),
                                     profile[i].y());
        }
    auto id = [n](std::size_t i, int j) {
        return static_cast<std::uint32_t>(i * static_cast<std::size_t>(n) +
                                          static_cast<std::size_t>((j + n) % n));
    };
    for (std::size_t i = 0; i + 1 < profile.size(); ++i)
        for (int j = 0; j < n; ++j) {
            const int s = static_cast<int>(i % 2);  // odd rings sit half a step ahead
            a.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j + s)});
            a.triangles.push_back({id(i, j + 1), id(i + 1, j + 1 + s), id(i + 1, j + s)});
        }
    const auto top = static_cast<std::uint32_t>(a.positions.size());
    a.positions.push_back(apex);
    for (int j = 0; j < n; ++j)
        a.triangles.push_back({id(profile.size() - 1, j), id(profile.size() - 1, j + 1), top});
    return *build_trimesh(a);
}

/// A "tooth in gingiva" surface of revolution about +z: a floor annulus (z = 0, r from
/// `radius + floor` in to `radius`, open at its outer rim), a wall (r = `radius`, z from 0 to
/// `height`) and a fan cap on top. Floor and wall meet at a 90 degree concave crease along mesh
/// edges (the circle r = radius, z = 0). Rings are staggered by half a step; edges ~`edge` (mm).
TriMesh stepped_cup(double radius, double floor, double height, double edge) {
    std::vector<Eigen::Vector2d> profile;  // (r, z)
    const int nf = static_cast<int>(std::round(floor / edge));
    const int nw = static_cast<int>(std::round(height / edge));
    for (int i = 0; i < nf; ++i) profile.emplace_back(radius + floor * (nf - i) / nf, 0.0);
    for (int i = 0; i <= nw; ++i) profile.emplace_back(radius, height * i / nw);
    const int n = static_cast<int>(std::round(2 * std::numbers::pi * radius / edge));
    return revolved(profile, n, {0.0, 0.0, height}, [](std::size_t, int) { return 0.0; });
}

/// A closed "crown stump" about +z with a convex rim: a wall (r = `radius`, z from -2 to 0), a top
/// annulus (z = 0, r from `radius` in to `radius` - 1) and a fan cap. The rim (r = `radius`,
/// z = 0) is a 90 degree convex crease along mesh edges. Rings are `across` apart, edges along
/// them ~`along`; each vertex is moved along its ring by up to `jitter` of a step (uneven
/// triangles and slivers, as on a fused tooth), reproducibly from `seed`.
TriMesh rimmed_stump(double radius, double along, double across, double jitter, unsigned seed) {
    std::vector<Eigen::Vector2d> profile;  // (r, z)
    for (int i = 0; i * across < 2.0 - 1e-9; ++i) profile.emplace_back(radius, -2.0 + i * across);
    profile.emplace_back(radius, 0.0);
    for (int i = 1; i * across < 1.0; ++i) profile.emplace_back(radius - i * across, 0.0);
    const int n = static_cast<int>(std::round(2 * std::numbers::pi * radius / along));
    std::mt19937 rng(seed);  // drawn ring by ring, vertex by vertex, as revolved() asks
    return revolved(profile, n, {0.0, 0.0, 0.0}, [&](std::size_t, int) {
        const double u = static_cast<double>(rng() % 20001) / 10000.0 - 1.0;  // [-1, 1]
        return jitter * u;
    });
}

/// The largest step back (mm, tangentially) of a closed loop's polar angle about +z.
double largest_back_step(const std::vector<Eigen::Vector3d>& loop) {
    double worst = 0.0;
    for (std::size_t k = 0; k < loop.size(); ++k) {
        const Eigen::Vector2d p = loop[k].head<2>(), q = loop[(k + 1) % loop.size()].head<2>();
        const double d = std::atan2(p.x() * q.y() - p.y() * q.x(), p.dot(q));
        worst = std::max(worst, -d * std::min(p.norm(), q.norm()));
    }
    return worst;
}

double min_edge(const std::vector<Eigen::Vector3d>& loop) {
    double e = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < loop.size(); ++k)
        e = std::min(e, (loop[(k + 1) % loop.size()] - loop[k]).norm());
    return e;
}

TEST(CutCrease, LoopZigzaggingAcrossACreaseCutsAlongIt) {
    // Loop points 0.14 mm apart along the crease, `delta` off it, alternately on the wall and on
    // the floor (or on a random side). delta 0.03, alternating: the closing walk reached the start
    // through the first walk's second vertex and the cut failed (375 of 377 vertices "in detours").
    const double radius = 4.0;
    const TriMesh cup = stepped_cup(radius, 2.0, 2.0, 0.12);
    for (double delta : {0.0, 0.01, 0.03, 0.06}) {
        for (bool random_side : {false, true}) {
            std::mt19937 rng(7);
            std::vector<Eigen::Vector3d> loop;
            const int m = 180;
            for (int k = 0; k < m; ++k) {
                const double t = 2 * std::numbers::pi * k / m + 0.013;
                const bool wall = random_side ? rng() % 2 == 0 : k % 2 == 0;
                const double r = wall ? radius : radius + delta, z = wall ? delta : 0.0;
                loop.emplace_back(r * std::cos(t), r * std::sin(t), z);
            }
            SCOPED_TRACE("delta " + std::to_string(delta) +
                         (random_side ? ", random sides" : ", alternating"));
            auto cut = cut_along_polyline(cup, loop);
            ASSERT_TRUE(cut) << cut.error().message;
            // The whole loop, not a piece of it: as long as the loop, near it, no splinters.
            auto [mean, max] = testing::polyline_deviation(cut->cut_loop, loop);
            EXPECT_LE(max, delta + 0.005);
            EXPECT_GT(static_cast<double>(cut->cut_loop.size()), 0.5 * m);
            EXPECT_GT(min_edge(cut->cut_loop), 0.004);
            // The crown is the wall and cap (away from the open rim): nothing of the floor beyond
            // the loop, give or take a snap (0.2 of a 0.12 mm edge).
            const MeshInfo info = analyze_mesh(cut->crown);
            EXPECT_EQ(info.boundary_loops, 1u);
            EXPECT_EQ(info.degenerate_faces, 0u);
            for (auto v : cut->crown.vertices()) {
                const Eigen::Vector3d p = to_eigen(cut->crown.point(v));
                EXPECT_LE(std::hypot(p.x(), p.y()), radius + delta + 0.025);
            }
        }
    }
}

TEST(CutCrease, LoopJustInsideBelowAConvexRimHasNoSpikes) {
    // Loop points 0.14 mm apart along the rim, 0.02-0.06 mm inside the stump (below the wall and
    // the top both), as a margin traced on the scan lies against the fused tooth's coarse mesh;
    // the preparation's snap fractions. Before the fix 9 of these 10 cuts stepped back along the
    // rim, 7 by more than the 0.05 mm the preparation allows (up to 0.16 mm); after: 0.2 um at
    // most.
    const double radius = 4.0;
    for (double snap : {0.02, 0.05}) {
        for (unsigned seed = 0; seed < 5; ++seed) {
            SCOPED_TRACE("snap " + std::to_string(snap) + ", mesh seed " + std::to_string(seed));
            const TriMesh stump = rimmed_stump(radius, 0.25, 0.15, 0.3, seed);
            std::mt19937 rng(100 + seed);
            std::vector<Eigen::Vector3d> loop;
            const int m = static_cast<int>(std::round(2 * std::numbers::pi * radius / 0.14));
            for (int k = 0; k < m; ++k) {
                const double t = 2 * std::numbers::pi * (k + 0.37) / m;
                const double d = 0.02 + 0.04 * static_cast<double>(rng() % 10001) / 10000.0;
                loop.emplace_back((radius - d) * std::cos(t), (radius - d) * std::sin(t), -d);
            }
            CutOptions co;
            co.snap_fraction = snap;
            auto cut = cut_along_polyline(stump, loop, co);
            ASSERT_TRUE(cut) << cut.error().message;
            const double back = largest_back_step(cut->cut_loop);
            auto [mean, max] = testing::polyline_deviation(cut->cut_loop, loop);
            std::printf(
                "[ rim, snap %.2f, mesh %u ] %zu loop vertices, back step %.4f mm, "
                "loop->points mean %.4f max %.4f mm\n",
                snap, seed, cut->cut_loop.size(), back, mean, max);
            EXPECT_LT(back, 0.01);
            EXPECT_LE(max, 0.07);
        }
    }
}

TEST(CutCrease, SampleSeed3TracedMarginCuts) {
    // The built-in sample case of seed 3 (`crownprep sample --seed 3`): its margin picks, traced,
    // then cut. Before the fix: "the loop touches or crosses itself (1118 of 1149 walk vertices in
    // detours)". After: ~990 loop vertices within 0.042 mm of the traced margin, none closer than
    // 0.0007 mm to the next (before, on the seeds that did cut: down to 0 mm, with degenerate
    // faces).
    auto a = make_molar(molar_params_from_seed(3));
    ASSERT_TRUE(a) << a.error().message;
    ScanOptions so;
    so.seed = 3;
    auto scan = make_scan(*a, so);
    ASSERT_TRUE(scan) << scan.error().message;
    std::vector<Eigen::Vector3d> picks;  // as the sample case places them
    const auto& truth = a->gingival_margin;
    for (std::size_t i = 0; i < 8; ++i) picks.push_back(truth[i * truth.size() / 8]);
    auto tracer = MarginTracer::create(*scan);
    ASSERT_TRUE(tracer) << tracer.error().message;
    auto line = tracer->trace_closed(picks);
    ASSERT_TRUE(line) << line.error().message;
    auto cut = cut_along_polyline(*scan, line->points);
    ASSERT_TRUE(cut) << cut.error().message;
    auto [mean, max] = testing::polyline_deviation(cut->cut_loop, line->points);
    const MeshInfo info = analyze_mesh(cut->crown);
    std::printf(
        "[ seed 3 cut ] %zu loop vertices over %.2f mm, %d inserted; loop->traced mean %.4f max "
        "%.4f mm; "
        "shortest loop edge %.5f mm; crown %zu faces, %zu degenerate\n",
        cut->cut_loop.size(), line->length_mm, cut->inserted_vertices, mean, max,
        min_edge(cut->cut_loop), info.faces, info.degenerate_faces);
    EXPECT_LE(mean, 0.015);
    EXPECT_LE(max, 0.06);
    EXPECT_LT(static_cast<double>(cut->cut_loop.size()), 36.0 * line->length_mm);
    EXPECT_GT(min_edge(cut->cut_loop), 1e-4);
    EXPECT_EQ(info.boundary_loops, 1u);
    EXPECT_LE(info.degenerate_faces, 2u);
    EXPECT_GT(info.faces, 40000u);
}

}  // namespace
}  // namespace crownprep::geo
