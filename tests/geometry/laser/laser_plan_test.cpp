// Laser path planning on analytic cases: a box with a box preparation, a cylinder with a
// convergent preparation, a leaning preparation that needs a tilted beam; and bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>

#include "geometry/laser/plan_laser_path.h"
#include "geometry/laser/tissue_ablation.h"
#include "geometry/laser/laser_fixture.h"

namespace crownprep {
namespace {

using namespace geo;
using namespace laser_fixture;

constexpr double kDeg = std::numbers::pi / 180.0;

LaserPlanOptions all_dentine() {
    LaserPlanOptions o;
    o.material.enamel_thickness_mm = 0.0;
    return o;
}

const LaserPath& box_path() {
    static const LaserPath path = [] {
        const auto t0 = std::chrono::steady_clock::now();
        auto p = plan_laser_path(box_original(), box_prepared(), Axis{{0, 0, 0}, {0, 0, 1}}, {},
                                 all_dentine());
        std::printf("box: planned in %.2f s\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        EXPECT_TRUE(p) << p.error().message;
        return std::move(*p);
    }();
    return path;
}

TEST(LaserPlan, BoxVolumeDirectionAndLayers) {
    const LaserPath& path = box_path();
    EXPECT_NEAR(path.volume_mm3, kBoxRemoval, 0.005 * kBoxRemoval);
    EXPECT_NEAR(path.unreachable_mm3, 0.0, 1e-6);
    EXPECT_LT((path.direction - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
    ASSERT_FALSE(path.layers.empty());
    // 7 mm from the top (z = 5) to the shoulder (z = 0) in 0.1 mm steps (+ finishing layers).
    EXPECT_GE(path.layers.size(), 50u);
    EXPECT_LE(path.layers.size(), 53u);
    EXPECT_NEAR(path.layers.front().focus.z(), 4.95, 1e-6);
    for (const PathLayer& l : path.layers) {
        EXPECT_LT((l.direction - path.direction).norm(), 1e-12);
        EXPECT_GE(l.passes, 1);
    }
    const TrackProfile pd = track_profile(path.laser, path.material.dentine);
    // A 0.1 mm layer of dentine takes about 0.1 / pass depth passes: the hatch's mean pass count
    // (weighted by length; odd and even passes hatch on two sets of lines) in mid-job layers.
    for (int li : {10, 25, 40}) {
        double weighted = 0, length = 0;
        for (const PathPolyline& pl : path.layers[std::size_t(li)].polylines)
            if (pl.laser && !pl.contour) {
                weighted += pl.length_mm() * pl.pass_count();
                length += pl.length_mm();
            }
        EXPECT_NEAR(2 * weighted / length, 0.1 / pd.pass_depth_mm, 1.0) << "layer " << li;
    }
    std::size_t total = 0, most = 0;
    int most_at = 0;
    for (const PathLayer& L : path.layers) {
        total += L.polylines.size();
        if (L.polylines.size() > most) {
            most = L.polylines.size();
            most_at = L.index;
        }
    }
    std::printf("box: %zu polylines in all, most %zu in layer %d\n", total, most, most_at);
    for (int li : {0, 10, 25, 40, most_at, int(path.layers.size()) - 1}) {
        const PathLayer& L = path.layers[std::size_t(li)];
        std::size_t marks = 0, jumps = 0, contour = 0;
        double jl = 0;
        for (const PathPolyline& pl : L.polylines) {
            if (pl.laser)
                ++marks;
            else {
                ++jumps;
                jl += pl.length_mm() * pl.pass_count();
            }
            if (pl.laser && pl.points.size() > 2) ++contour;
        }
        std::map<int, int> hist;
        double far_r = 0;
        for (const PathPolyline& pl : L.polylines)
            if (pl.laser && !pl.contour) {
                hist[pl.pass_count()]++;
                if (pl.pass_count() > 8)
                    far_r = std::max(far_r, pl.points[0].head<2>().cwiseAbs().maxCoeff());
            }
        for (auto [k, v] : hist) std::printf("  %d:%d", k, v);
        std::printf("\n  high counts up to r=%.3f\n", far_r);
        std::printf(
            "layer %d: z %.2f passes %d, %zu marks (%zu multi-point), %zu jumps, jump length %.0f "
            "mm\n",
            li, L.focus.z(), L.passes, marks, contour, jumps, jl);
    }
    std::printf(
        "box: %zu layers, %.1f min (marking %.1f, jumps %.1f, changes %.1f s), %.0f mm, %llu "
        "pulses, "
        "pass depth %.2f um, predicted residual %.3f mm3\n",
        path.layers.size(), path.totals.time_s / 60, path.totals.marking_time_s,
        path.totals.jump_time_s, path.totals.layer_change_time_s, path.totals.length_mm,
        (unsigned long long)path.totals.pulses, pd.pass_depth_mm * 1000,
        path.predicted_residual_mm3);
}

TEST(LaserPlan, BoxHatchSpacingEqualsSpotTimesOneMinusOverlap) {
    const LaserPath& path = box_path();
    const double h = path.laser.spot_diameter_mm * (1 - path.laser.overlap);
    int checked = 0;
    for (const PathLayer& l : path.layers) {
        const Eigen::Vector2d nrm(-std::sin(l.hatch_angle_rad), std::cos(l.hatch_angle_rad));
        // Odd passes hatch on one set of lines, even passes on the set shifted by h/2.
        std::vector<double> offsets[2];
        for (const PathPolyline& pl : l.polylines) {
            if (!pl.laser || pl.contour) continue;
            ASSERT_EQ(pl.points.size(), 2u);
            const Eigen::Vector2d d = (pl.points[1] - pl.points[0]).head<2>();
            EXPECT_LT(std::abs(d.normalized().dot(nrm)), 1e-9) << "layer " << l.index;
            offsets[pl.first_pass % 2].push_back(pl.points[0].head<2>().dot(nrm));
        }
        for (auto& set : offsets) {
            if (set.size() < 2) continue;
            std::sort(set.begin(), set.end());
            double min_gap = 1e9;
            for (std::size_t k = 1; k < set.size(); ++k) {
                const double gap = set[k] - set[0];
                EXPECT_NEAR(gap / h, std::round(gap / h), 1e-6) << "layer " << l.index;
                if (set[k] - set[k - 1] > 1e-9) min_gap = std::min(min_gap, set[k] - set[k - 1]);
            }
            EXPECT_NEAR(min_gap, h, 1e-9) << "layer " << l.index;
        }
        if (!offsets[0].empty() && !offsets[1].empty()) {
            const double shift = (offsets[1][0] - offsets[0][0]) / h;
            EXPECT_NEAR(shift - std::floor(shift), 0.5, 1e-6) << "layer " << l.index;
        }
        ++checked;
    }
    EXPECT_GT(checked, 40);
}

TEST(LaserPlan, BoxPathStaysInsideTheRemovalWithinHalfASpot) {
    const LaserPath& path = box_path();
    const double half_spot = 0.5 * path.laser.spot_diameter_mm;
    // (1) No mark beyond the tooth's outline by more than half a spot, in any layer.
    // (2) Below the core's top (z = 3) the removal is the ring: marks over the core are only the
    //     planner's corrections of a pass or two of residual left on the core's top (it keeps a
    //     model of the surface): under 1 % of a layer's marking.
    double worst_out = -1, worst_core_share = 0;
    int worst_layer = -1;
    for (const PathLayer& l : path.layers) {
        const bool ring = l.focus.z() < 3.0;
        double marked = 0, over_core = 0;
        for (const PathPolyline& pl : l.polylines) {
            if (!pl.laser) continue;
            for (std::size_t s = 0; s + 1 < pl.points.size(); ++s) {
                const double len = (pl.points[s + 1] - pl.points[s]).norm() * pl.pass_count();
                marked += len;
                for (int q = 0; q <= 8; ++q) {
                    const Eigen::Vector2d p =
                        (pl.points[s] + (pl.points[s + 1] - pl.points[s]) * (q / 8.0)).head<2>();
                    const double r = p.cwiseAbs().maxCoeff();
                    if (r - 5.0 > worst_out) {
                        worst_out = r - 5.0;
                        worst_layer = l.index;
                    }
                    if (ring && r < 3.0 - half_spot) over_core += len / 9;
                }
            }
        }
        if (ring && marked > 0) worst_core_share = std::max(worst_core_share, over_core / marked);
    }
    EXPECT_LE(worst_out, half_spot) << "layer " << worst_layer;
    EXPECT_LT(worst_core_share, 1e-2);
    std::printf(
        "box: marks stay within %.1f um of the outline; over the core below its top at most %.3f "
        "%% of a layer\n",
        std::max(0.0, worst_out) * 1000, 100 * worst_core_share);
}

TEST(LaserPlan, BoxLeavesNoUnreachedArea) {
    const LaserPath& path = box_path();
    const double h = path.laser.spot_diameter_mm * (1 - path.laser.overlap);
    const TrackProfile pd = track_profile(path.laser, path.material.dentine);
    // Every point of a layer's removal cross-section, away from the design walls by the beam's
    // clearance (the groove radius), lies within one line spacing of a mark of that layer (all its
    // passes together: a piece whose count is reached early stops marking, so no single pass
    // need cover all of it). Distances come from a distance transform of
    // the marks drawn on a 4 um raster (quantisation below 3 um).
    int layers = 0, worst_layer = -1;
    double worst = 0;
    Eigen::Vector2d where = Eigen::Vector2d::Zero();
    const double column = 0.019;  // the planner's column pitch: the wall is known to half of it
    for (const PathLayer& l : path.layers) {
        // Every fifth layer; not the last, which only corrects what the one before left.
        if (l.index % 5 || l.index + 1 == int(path.layers.size())) continue;
        const bool ring = l.focus.z() < 3.0;
        const double inner = ring ? 3.0 + pd.radius_mm + 0.5 * column : -1;
        const auto in_region = [&](const Eigen::Vector2d& p) {
            const double r = p.cwiseAbs().maxCoeff();
            return r < 5.0 - 0.001 && r > inner && p.minCoeff() > 0.6;
        };
        // One quadrant holds every kind of boundary: the outline, its corner, the core's wall.
        const auto d = laser_fixture::distance_to_marks(l, 0, {0.5, 0.5}, {5.1, 5.1}, 0.004);
        for (std::size_t k = 0; k < d.values.size(); ++k) {
            const Eigen::Vector2d p = d.position(k);
            if (!in_region(p)) continue;
            if (d.values[k] > worst) {
                worst = d.values[k];
                where = p;
                worst_layer = l.index;
            }
        }
        ++layers;
    }
    EXPECT_GT(layers, 5);
    EXPECT_LE(worst, h + 0.003);
    std::printf(
        "box: largest distance from a removal point to a mark %.1f um (spacing %.1f um) at (%.3f, "
        "%.3f), layer %d\n",
        worst * 1000, h * 1000, where.x(), where.y(), worst_layer);
}

TEST(LaserPlan, BoxTimeEqualsMarkingLengthOverSpeedPlusJumpsWithin1Percent) {
    const LaserPath& path = box_path();
    const PathTotals& t = path.totals;
    // Bookkeeping: the totals add up and the marking time is length / speed.
    EXPECT_NEAR(t.time_s, t.marking_time_s + t.jump_time_s + t.layer_change_time_s,
                1e-9 * t.time_s);
    EXPECT_NEAR(t.marking_time_s, t.length_mm / path.laser.scan_speed_mm_s,
                1e-9 * t.marking_time_s);
    EXPECT_NEAR(t.layer_change_time_s, (path.layers.size() - 1) * path.laser.layer_change_s, 1e-9);
    // Analytic marking length: each mm of track removes (pulse volume / pulse spacing) mm³, so
    // the removal volume fixes the length: L = V / (pass depth · line spacing).
    const TrackProfile pd = track_profile(path.laser, path.material.dentine);
    const double h = path.laser.spot_diameter_mm * (1 - path.laser.overlap);
    const double analytic_length = kBoxRemoval / (pd.pass_depth_mm * h);
    const double analytic_time =
        analytic_length / path.laser.scan_speed_mm_s + t.jump_time_s + t.layer_change_time_s;
    EXPECT_NEAR(t.time_s, analytic_time, 0.01 * analytic_time);
    EXPECT_NEAR(t.pulses, t.marking_time_s * path.laser.repetition_rate_khz * 1000, 1.0);
    std::printf("box: time %.1f s, analytic %.1f s (%.2f %%); length %.0f mm vs %.0f mm\n",
                t.time_s, analytic_time, 100 * (t.time_s / analytic_time - 1), t.length_mm,
                analytic_length);
}

TEST(LaserPlan, LeaningPreparationGetsATiltedBeam) {
    const TriMesh original = cylinder_original(96);
    const TriMesh prepared = leaning_prepared(10 * kDeg, 4 * kDeg, 96);
    const Axis axis{{0, 0, 0}, {0, 0, 1}};
    LaserPlanOptions o = all_dentine();
    o.grid_mm = 0.05;
    auto wide = LaserPlanner::create(original, prepared, axis, o);
    ASSERT_TRUE(wide) << wide.error().message;
    EXPECT_GT(wide->axis_unreachable_mm3(), 1.0);
    EXPECT_NEAR(wide->tilt_rad(), 10 * kDeg, 2.5 * kDeg);
    EXPECT_LT(wide->unreachable_mm3(), 0.01 * wide->removal_volume_mm3());
    // A 5° cone cannot reach under the overhang: reported, with a warning.
    o.cone_half_angle_rad = 5 * kDeg;
    Report report;
    auto narrow = LaserPlanner::create(original, prepared, axis, o, nullptr, &report);
    ASSERT_TRUE(narrow) << narrow.error().message;
    EXPECT_LE(narrow->tilt_rad(), 5 * kDeg + 1e-9);
    EXPECT_GT(narrow->unreachable_mm3(), 0.3);
    EXPECT_FALSE(report.empty());
    std::printf(
        "leaning prep: axis leaves %.2f mm3, tilt %.2f deg leaves %.3f mm3; 5 deg cone leaves %.2f "
        "mm3\n",
        wide->axis_unreachable_mm3(), wide->tilt_rad() / kDeg, wide->unreachable_mm3(),
        narrow->unreachable_mm3());
}

// The planner splits its column fields, clearance stamps, hatch sets, orderings and polylines
// among workers: the path must not depend on how many. The small block with a thin enamel skin
// has walls, a floor, both tissues and overscan at the material's edge.
TEST(LaserPlan, PathDoesNotDependOnTheWorkerCount) {
    const Axis axis{{0, 0, 0}, {0, 0, 1}};
    std::vector<LaserPath> paths;
    for (int threads : {1, 2, 3}) {
        LaserPlanOptions o;
        o.material.enamel_thickness_mm = 0.3;
        o.threads = threads;
        auto p = plan_laser_path(small_original(), small_prepared(), axis, {}, o);
        ASSERT_TRUE(p) << p.error().message;
        paths.push_back(std::move(*p));
    }
    ASSERT_GT(paths[0].layers.size(), 3u);
    for (std::size_t k = 1; k < paths.size(); ++k) {
        const LaserPath& a = paths[0];
        const LaserPath& b = paths[k];
        ASSERT_EQ(a.layers.size(), b.layers.size()) << "threads " << k + 1;
        EXPECT_EQ(a.totals.time_s, b.totals.time_s);
        for (std::size_t l = 0; l < a.layers.size(); ++l) {
            const auto& pa = a.layers[l].polylines;
            const auto& pb = b.layers[l].polylines;
            ASSERT_EQ(pa.size(), pb.size()) << "layer " << l << ", threads " << k + 1;
            for (std::size_t q = 0; q < pa.size(); ++q) {
                ASSERT_EQ(pa[q].first_pass, pb[q].first_pass);
                ASSERT_EQ(pa[q].last_pass, pb[q].last_pass);
                ASSERT_EQ(pa[q].pass_step, pb[q].pass_step);
                ASSERT_EQ(pa[q].contour, pb[q].contour);
                ASSERT_EQ(pa[q].points, pb[q].points) << "layer " << l << ", polyline " << q;
            }
        }
    }
}

TEST(LaserPlan, BadInputIsAnError) {
    const Axis axis{{0, 0, 0}, {0, 0, 1}};
    const TriMesh o = box_original(), p = box_prepared();
    auto empty = plan_laser_path(TriMesh{}, p, axis);
    ASSERT_FALSE(empty);
    EXPECT_EQ(empty.error().code, ErrorCode::InvalidInput);
    auto same = plan_laser_path(o, o, axis);
    ASSERT_FALSE(same);
    EXPECT_EQ(same.error().code, ErrorCode::InvalidInput);
    auto no_axis = plan_laser_path(o, p, Axis{{0, 0, 0}, {0, 0, 0}});
    ASSERT_FALSE(no_axis);
    EXPECT_EQ(no_axis.error().code, ErrorCode::InvalidInput);
    TriMesh nan = o;
    nan.set_point(*nan.vertices_begin(), {std::nan(""), 0, 0});
    auto bad_vertex = plan_laser_path(nan, p, axis);
    ASSERT_FALSE(bad_vertex);
    EXPECT_EQ(bad_vertex.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(bad_vertex.error().message.find("not finite"), std::string::npos);

    auto planner = LaserPlanner::create(o, p, axis, all_dentine());
    ASSERT_TRUE(planner) << planner.error().message;
    LaserParameters laser;
    laser.spot_diameter_mm = 0;
    auto r = planner->plan(laser);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("spot_diameter_mm"), std::string::npos);
    laser = {};
    laser.overlap = 1.0;
    EXPECT_FALSE(planner->plan(laser));
    laser = {};
    laser.average_power_w = 0.001;  // 0.18 J/cm²: below both thresholds
    r = planner->plan(laser);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("threshold"), std::string::npos);
    laser = {};
    laser.spot_diameter_mm = 0.01;  // 5 um spacing < half the 19 um planner pitch
    r = planner->plan(laser);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("wider spot"), std::string::npos) << r.error().message;
    // Said as what a user changes: the largest overlap the planner takes with this spot.
    laser = {};
    laser.overlap = 0.8;  // 7.6 um between lines: 0.75 is the most a 38 um spot allows
    r = planner->plan(laser);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("overlap of at most 0.75"), std::string::npos)
        << r.error().message;
    LaserPlanOptions opt;
    opt.material.enamel.threshold_fluence_j_cm2 = -1;
    auto bad_material = LaserPlanner::create(o, p, axis, opt);
    ASSERT_FALSE(bad_material);
    EXPECT_NE(bad_material.error().message.find("threshold_fluence"), std::string::npos);
}

TEST(LaserPlan, DegenerateInputDoesNotCrash) {
    const Axis axis{{0, 0, 0}, {0, 0, 1}};
    MeshArrays tri;
    tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    tri.triangles = {{0, 1, 2}};
    auto one = build_trimesh(tri);
    ASSERT_TRUE(one);
    auto r = plan_laser_path(*one, *one, axis);
    EXPECT_FALSE(r);
    // An open "design" (one triangle): everything above it goes.
    auto r2 = plan_laser_path(loft({{0, square(1)}, {1, square(1)}}), *one, axis);
    if (r2) {
        EXPECT_GT(r2->volume_mm3, 0.0);
    }
}

}  // namespace
}  // namespace crownprep
