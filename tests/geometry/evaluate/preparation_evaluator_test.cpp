// The evaluator on analytic preparations with known parameters (analytic_prep_fixture.h): it must
// recover them to stated tolerances, disagree with a design the preparation does not follow, work
// in any frame, and refuse bad input with a clear error.
#include "geometry/evaluate/preparation_evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/evaluate/analytic_prep_fixture.h"

namespace crownprep::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void print(const char* name, const Evaluation& e) {
    std::printf("[ %s ] axis passes %d (last change %.1e rad), tolerance %.3f mm, sections %d/%d\n",
                name, e.axis_iterations, e.axis_change_rad, e.unchanged_tolerance_mm,
                e.continuity.sections_valid, e.continuity.sections_total);
    std::printf("    occlusal %zu samples: mean %.5f sd %.5f [%.5f, %.5f] mm\n",
                e.occlusal_reduction.values.size(), e.occlusal_reduction.summary.mean,
                e.occlusal_reduction.summary.sd, e.occlusal_reduction.summary.min,
                e.occlusal_reduction.summary.max);
    std::printf("    shoulder (paper) mean %.5f sd %.5f [%.5f, %.5f] mm; all around [%.5f, %.5f]\n",
                e.shoulder_width.summary.mean, e.shoulder_width.summary.sd,
                e.shoulder_width.summary.min, e.shoulder_width.summary.max,
                e.circumference_shoulder_width.summary.min,
                e.circumference_shoulder_width.summary.max);
    std::printf("    convergence (paper) mean %.4f° [%.4f, %.4f]; all around [%.4f, %.4f]\n",
                e.convergence.summary.mean / kDeg, e.convergence.summary.min / kDeg,
                e.convergence.summary.max / kDeg, e.circumference_convergence.summary.min / kDeg,
                e.circumference_convergence.summary.max / kDeg);
}

/// Expected values and tolerances for one analytic case.
struct Expect {
    double occlusal_mm, width_mm, convergence_rad;
    double occlusal_tol_mm, width_tol_mm, convergence_tol_rad;
};

void expect_recovered(const Evaluation& e, const Expect& x) {
    ASSERT_EQ(e.shoulder_width.values.size(), 6u);
    ASSERT_EQ(e.convergence.values.size(), 3u);
    EXPECT_EQ(e.circumference_shoulder_width.values.size(), 36u);
    EXPECT_EQ(e.circumference_convergence.values.size(), 18u);
    EXPECT_GT(e.occlusal_reduction.values.size(), 100u);
    for (double v : e.occlusal_reduction.values) EXPECT_NEAR(v, x.occlusal_mm, x.occlusal_tol_mm);
    for (double v : e.circumference_shoulder_width.values)
        EXPECT_NEAR(v, x.width_mm, x.width_tol_mm);
    for (double v : e.circumference_convergence.values)
        EXPECT_NEAR(v, x.convergence_rad, x.convergence_tol_rad);
    for (double v : e.circumference_wall_angle.values)
        EXPECT_NEAR(v, 0.5 * x.convergence_rad, x.convergence_tol_rad);
}

fixtures::AnalyticPrepParams fast_params() {
    fixtures::AnalyticPrepParams p;
    p.columns = 192;
    p.row_spacing_mm = 0.12;
    return p;
}

// ------------------------------------------------------------------------------------------------
// Recovering the design.

TEST(PreparationEvaluator, RoundToothRecoversTheDesign) {
    const auto prep = fixtures::make_analytic_prep(fast_params());
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("round 2/1/6", *e);
    // Faceting (192 columns on a 5 mm circle: sagitta 0.3 µm) and the 0.01 mm resampling bound
    // these; the paper's own errors are 0.0096 mm / 0.0006 mm / 0.12°.
    expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.001, 0.001, 0.01 * kDeg});
    EXPECT_EQ(e->axis_source, AxisSource::InnerMargin);
    EXPECT_LT(std::acos(std::min(1.0, e->axis.direction.dot(prep.axis.direction))), 0.01 * kDeg);
    EXPECT_TRUE(e->report.empty()) << e->report.warnings.front();
}

TEST(PreparationEvaluator, SecondStandardRecovered) {
    auto p = fast_params();
    p.occlusal_reduction_mm = 1.0;
    p.shoulder_width_mm = 0.5;
    p.convergence_rad = 4.0 * kDeg;
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("round 1/0.5/4", *e);
    expect_recovered(*e, {1.0, 0.5, 4.0 * kDeg, 0.001, 0.001, 0.01 * kDeg});
}

TEST(PreparationEvaluator, OvalAndRoundedRectangleMeasuredPerpendicularToTheOutline) {
    for (auto shape :
         {fixtures::PrepOutline::Shape::Ellipse, fixtures::PrepOutline::Shape::RoundedRectangle}) {
        auto p = fast_params();
        p.outline.shape = shape;
        p.outline.a = 5.6;
        p.outline.b = 4.6;
        p.outline.corner_radius = 2.6;
        p.columns = 256;
        const auto prep = fixtures::make_analytic_prep(p);
        auto e = evaluate_preparation(prep.original, prep.prepared);
        ASSERT_TRUE(e) << e.error().message;
        print(shape == fixtures::PrepOutline::Shape::Ellipse ? "ellipse" : "rounded rectangle", *e);
        // The outline normal comes from a 0.75 mm chord of a margin made of mesh vertices; a
        // radial section would read w / cos(normal vs radius), up to 1.04 mm here.
        expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.002, 0.003, 0.05 * kDeg});
    }
}

TEST(PreparationEvaluator, RoundedInnerCornerUsesTheVirtualSharpCorner) {
    auto p = fast_params();
    p.inner_corner_radius_mm = 0.3;
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("rounded corner r 0.3", *e);
    expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.001, 0.003, 0.03 * kDeg});
    // The inner turning point is the intersection of the ledge and wall lines, not a point on the
    // fillet (which lies up to r·(1/cos(45°+α/4) − 1) ≈ 0.11 mm away from it).
    for (const auto& q : e->inner_margin)
        EXPECT_LT(fixtures::distance_to_closed_polyline(q, prep.inner_margin), 0.005);
}

TEST(PreparationEvaluator, NoisyScanWithinNoiseLevelTolerances) {
    auto p = fast_params();
    p.noise_mm = 0.005;  // a good lab scanner; the untouched root is noisy too
    p.seed = 7;
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("noisy 5 µm", *e);
    EXPECT_GT(e->unchanged_tolerance_mm, 0.015);  // estimated from the noise: 5 σ
    EXPECT_LT(e->unchanged_tolerance_mm, 0.04);
    expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.025, 0.02, 0.5 * kDeg});
    EXPECT_NEAR(e->occlusal_reduction.summary.mean, 2.0, 0.002);
    EXPECT_NEAR(e->circumference_shoulder_width.summary.mean, 1.0, 0.005);
    EXPECT_NEAR(e->circumference_convergence.summary.mean, 6.0 * kDeg, 0.1 * kDeg);
}

TEST(PreparationEvaluator, TiltedYUpFrameAndScallopedMargin) {
    auto p = fast_params();
    p.frame = fixtures::y_up_tilted_frame();
    p.scallop_mm = 0.6;  // margin 0.6 mm higher mesially and distally, like a real gingival line
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("tilted y-up, scalloped", *e);
    expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.002, 0.003, 0.05 * kDeg});
    const double tilt = std::acos(std::min(1.0, e->axis.direction.dot(prep.axis.direction)));
    std::printf("    axis off the true axis by %.4f°\n", tilt / kDeg);
    EXPECT_LT(tilt, 0.05 * kDeg);
    EXPECT_GT(e->axis.direction.y(), 0.9);  // occlusal is +y
    // The scallop is a smooth margin: the height steps between 5° sections stay small.
    EXPECT_LT(e->continuity.largest_inner_step_mm, 0.15);
    EXPECT_GT(e->continuity.largest_inner_step_mm, 0.01);
}

TEST(PreparationEvaluator, TaperedRootAndBulgingCrownLikeATooth) {
    // The root narrows 8° below the margin and the crown bulged 0.6 mm above it: the margin is
    // where the ledge leaves the original surface, not where a straight root line would meet it.
    auto p = fast_params();
    p.root_taper_rad = 8.0 * kDeg;
    p.crown_bulge_mm = 0.6;
    p.scallop_mm = 0.4;
    p.frame = fixtures::y_up_tilted_frame();
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("tapered root, bulging crown", *e);
    EXPECT_DOUBLE_EQ(e->unchanged_tolerance_mm, 0.01);  // the root's vertices are exact copies
    expect_recovered(*e, {2.0, 1.0, 6.0 * kDeg, 0.001, 0.002, 0.02 * kDeg});
    for (const auto& s : e->sections)
        EXPECT_LT(fixtures::distance_to_closed_polyline(s.to_world(s.outer_margin), prep.margin),
                  0.002);
}

TEST(PreparationEvaluator, ChamferHasNoFlatLedgeAndIsMeasuredToTheVirtualCorner) {
    // The concave arc takes the whole width (tangent to the plane through the margin and to the
    // wall): there is no flat ledge at all, and the width is the horizontal distance from the
    // margin to where the wall line meets the plane through the margin.
    for (double w : {1.0, 0.5}) {
        auto p = fast_params();
        p.shoulder_width_mm = w;
        const double h = 0.5 * p.convergence_rad;
        p.inner_corner_radius_mm = w * std::cos(h) / (1.0 - std::sin(h));
        const auto prep = fixtures::make_analytic_prep(p);
        auto e = evaluate_preparation(prep.original, prep.prepared);
        ASSERT_TRUE(e) << e.error().message;
        print(w == 1.0 ? "chamfer 1 mm" : "chamfer 0.5 mm", *e);
        expect_recovered(*e, {2.0, w, 6.0 * kDeg, 0.001, 0.002, 0.05 * kDeg});
        EXPECT_NE(e->sections[0].note.find("no flat ledge"), std::string::npos)
            << e->sections[0].note;
    }
}

TEST(PreparationEvaluator, ShortWallUnderASteepCuspSlope) {
    // A tall cusp (slope ~65° next to the wall) over a wall only ~0.4 mm high, as on real premolar
    // crowns prepared 1.5 mm above their cervical end: the steep slope also rises "vertically",
    // but the axial wall is the straight part that rises from the ledge.
    auto p = fast_params();
    p.shoulder_width_mm = 0.5;
    p.convergence_rad = 4.0 * kDeg;
    p.occlusal_reduction_mm = 1.0;
    p.dome_height_mm = 8.76;
    p.dome_radius_mm = 6.0;
    p.side_top_mm = -2.43;
    p.bottom_z_mm = -3.0;
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions o;
    o.occlusal_inset_mm = 0.3;
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    print("short wall, steep cusp", *e);
    const double wall = e->sections[0].occlusal_boundary.y() - e->sections[0].inner_turning.y();
    std::printf("    wall %.3f mm high\n", wall);
    EXPECT_LT(wall, 1.0);
    for (double v : e->circumference_shoulder_width.values) EXPECT_NEAR(v, 0.5, 0.002);
    // Taking the cusp slope for the wall would read ~25° per side; the short wall's fit picks up a
    // little of the faceted crease (0.03° per side).
    for (double v : e->circumference_convergence.values) EXPECT_NEAR(v, 4.0 * kDeg, 0.1 * kDeg);
    // Both meshes facet the 60°-steep cusp differently (rows 0.12 mm apart): ±0.004 mm along the
    // axis.
    for (double v : e->occlusal_reduction.values) EXPECT_NEAR(v, 1.0, 0.005);
}

TEST(PreparationEvaluator, WallShorterThanTheSeedWindowUnderASteepCuspSlope) {
    // As above with a wall of ~0.2 mm (seen on a real lower molar designed 1 mm / 0.5 mm / 4°):
    // shorter than the wall fit's 0.3 mm seed window, while the cusp slope's straight facets
    // above it would seed a fit of their own (~25° per side).
    auto p = fast_params();
    p.shoulder_width_mm = 0.5;
    p.convergence_rad = 4.0 * kDeg;
    p.occlusal_reduction_mm = 1.0;
    p.dome_height_mm = 8.76;
    p.dome_radius_mm = 6.0;
    p.side_top_mm = -2.63;
    p.bottom_z_mm = -3.0;
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions o;
    o.occlusal_inset_mm = 0.3;
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    print("0.2 mm wall, steep cusp", *e);
    const double wall = e->sections[0].occlusal_boundary.y() - e->sections[0].inner_turning.y();
    std::printf("    wall %.3f mm high, straight %.3f mm\n", wall,
                e->sections[0].wall_line.length_mm);
    EXPECT_LT(e->sections[0].wall_line.length_mm, 0.3);
    for (double v : e->circumference_shoulder_width.values) EXPECT_NEAR(v, 0.5, 0.002);
    for (double v : e->circumference_convergence.values) EXPECT_NEAR(v, 4.0 * kDeg, 0.3 * kDeg);
}

TEST(PreparationEvaluator, SmallOcclusalSurfaceIsSampledFinerWithAWarning) {
    // A premolar under 2 mm / 1 mm leaves an occlusal table about 2 mm across: the default
    // 0.5 mm inset and 0.2 mm grid can hold no point. Here a large inset stands in for it: the
    // evaluator refines the grid, then halves the inset, and says so.
    const auto prep = fixtures::make_analytic_prep(fast_params());
    EvaluateOptions o;
    o.occlusal_inset_mm = 3.6;
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    std::printf("    %zu occlusal samples\n", e->occlusal_samples.size());
    EXPECT_GE(e->occlusal_samples.size(), 5u);
    bool warned = false;
    for (const auto& w : e->report.warnings) warned |= w.find("small occlusal surface") == 0;
    EXPECT_TRUE(warned);
    for (double v : e->occlusal_reduction.values) EXPECT_NEAR(v, 2.0, 1e-3);
    // Nothing inside even half the inset: a clear error.
    o.occlusal_inset_mm = 9.0;
    auto none = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_FALSE(none);
    EXPECT_EQ(none.error().code, ErrorCode::NotFound);
}

// ------------------------------------------------------------------------------------------------
// Disagreeing when it should.

TEST(PreparationEvaluator, ReportsWhatWasBuiltNotWhatWasAsked) {
    auto p = fast_params();
    p.convergence_rad = 5.0 * kDeg;  // built with 5°...
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions o;
    o.design = DesignValues{2.0, 1.0, 6.0 * kDeg};  // ...asked for 6°
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_NEAR(e->convergence.summary.mean, 5.0 * kDeg, 0.01 * kDeg);
    ASSERT_TRUE(e->convergence.error);
    EXPECT_NEAR(e->convergence.error->mean, 1.0 * kDeg, 0.01 * kDeg);
    EXPECT_NEAR(e->convergence.error->min, 1.0 * kDeg, 0.01 * kDeg);
    ASSERT_TRUE(e->shoulder_width.error);
    EXPECT_LT(e->shoulder_width.error->max, 0.001);
    EXPECT_LT(e->occlusal_reduction.error->max, 0.001);
    EXPECT_EQ(*e->convergence.design, 6.0 * kDeg);
}

TEST(PreparationEvaluator, ShallowerOcclusalAndNarrowerShoulderAreSeen) {
    auto p = fast_params();
    p.occlusal_reduction_mm = 1.7;
    p.shoulder_width_mm = 0.8;
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions o;
    o.design = DesignValues{2.0, 1.0, 6.0 * kDeg};
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_NEAR(e->occlusal_reduction.error->mean, 0.3, 0.001);
    EXPECT_NEAR(e->shoulder_width.error->mean, 0.2, 0.001);
    EXPECT_LT(e->convergence.error->max, 0.01 * kDeg);
}

// ------------------------------------------------------------------------------------------------
// Axis sources, feature points, sections for the viewer.

TEST(PreparationEvaluator, GivenAxisAndManualInnerMargin) {
    auto p = fast_params();
    p.outline.shape = fixtures::PrepOutline::Shape::Ellipse;
    p.outline.a = 5.5;
    p.outline.b = 4.5;
    p.frame = fixtures::y_up_tilted_frame(0.1);
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions given;
    given.axis = prep.axis;
    given.axis->direction = -given.axis->direction;  // pointing rootward: reversed with a warning
    auto a = evaluate_preparation(prep.original, prep.prepared, given);
    ASSERT_TRUE(a) << a.error().message;
    EXPECT_EQ(a->axis_source, AxisSource::Given);
    EXPECT_EQ(a->axis_iterations, 1);
    EXPECT_GT(a->axis.direction.dot(prep.axis.direction), 0.999999);
    EXPECT_FALSE(a->report.empty());
    expect_recovered(*a, {2.0, 1.0, 6.0 * kDeg, 0.002, 0.003, 0.05 * kDeg});

    EvaluateOptions manual;
    manual.inner_margin = prep.inner_margin;
    auto m = evaluate_preparation(prep.original, prep.prepared, manual);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->axis_source, AxisSource::ManualMargin);
    EXPECT_LT(std::acos(std::min(1.0, m->axis.direction.dot(prep.axis.direction))), 0.01 * kDeg);
    expect_recovered(*m, {2.0, 1.0, 6.0 * kDeg, 0.002, 0.003, 0.05 * kDeg});
}

TEST(PreparationEvaluator, FeaturePointsAndSectionsForTheViewer) {
    const auto prep = fixtures::make_analytic_prep(fast_params());
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    ASSERT_EQ(e->sections.size(), 72u);
    ASSERT_EQ(e->paper_sections.size(), 6u);
    EXPECT_EQ(e->paper_sections[0], 0);
    EXPECT_EQ(e->paper_sections[1], 36);
    EXPECT_EQ(e->paper_sections[2], 12);
    EXPECT_EQ(e->circumference_sections.size(), 36u);
    EXPECT_EQ(e->inner_margin.size(), 72u);
    for (const auto& q : e->inner_margin)
        EXPECT_LT(fixtures::distance_to_closed_polyline(q, prep.inner_margin), 0.002);
    for (const auto& s : e->sections) {
        ASSERT_TRUE(s.valid) << s.note;
        EXPECT_GT(s.profile.size(), 20u);
        EXPECT_GT(s.original_profile.size(), 20u);
        EXPECT_LT(fixtures::distance_to_closed_polyline(s.to_world(s.outer_margin), prep.margin),
                  0.002);
        EXPECT_NEAR(s.to_world(s.occlusal_boundary).z(), s.to_world(s.inner_turning).z() + 3.4,
                    0.4);
        EXPECT_NEAR(s.ledge_angle_rad, 0.0, 0.01 * kDeg);
        EXPECT_EQ(s.undercut_mm, 0.0);
        EXPECT_LT(s.wall_line.rms_mm, 0.001);
        EXPECT_GT(s.wall_line.length_mm, 2.5);
    }
    EXPECT_TRUE(e->continuity.inner_closed);
    EXPECT_EQ(e->continuity.outer_loops, 1);
    EXPECT_NEAR(e->continuity.outer_length_mm, 2 * std::numbers::pi * 5.0, 0.01);
    EXPECT_NEAR(e->continuity.largest_gap_rad, 5.0 * kDeg, 1e-9);
    EXPECT_LT(e->continuity.largest_inner_step_mm, 0.001);
    EXPECT_NEAR(e->continuity.largest_inner_jump_mm, 2 * 4.0 * std::sin(2.5 * kDeg), 0.01);
}

// ------------------------------------------------------------------------------------------------
// Beyond the paper: maps, volume, pulp.

TEST(PreparationEvaluator, MapsVolumeAndPulp) {
    auto p = fast_params();
    p.with_pulp = true;
    p.pulp_clearance_mm = 1.4;
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared, {}, &prep.pulp);
    ASSERT_TRUE(e) << e.error().message;
    const auto& m = e->maps;
    ASSERT_EQ(m.reduction_thickness_mm.size(), prep.prepared.n_vertices());
    // Untouched root: 0; the occlusal surface lies d along the axis below a dome of slope ≤ 19°:
    // its distance to the original is between d·cos(19°) and d.
    for (auto v : prep.prepared.vertices()) {
        const Eigen::Vector3d x = to_eigen(prep.prepared.point(v));
        if (x.z() < -0.05) {
            EXPECT_LT(m.reduction_thickness_mm[v.idx()], 1e-9);
            EXPECT_FALSE(m.changed[v.idx()]);
        }
        if (x.head<2>().norm() < 3.0 && x.z() > 2.0) {
            EXPECT_LE(m.reduction_thickness_mm[v.idx()], 2.0 + 1e-6);
            EXPECT_GT(m.reduction_thickness_mm[v.idx()], 2.0 * std::cos(19 * kDeg));
            EXPECT_GT(m.draft_rad[v.idx()], 70 * kDeg);
        }
        const double r = x.head<2>().norm();
        if (x.z() > 0.5 && x.z() < 3.0 && r > 3.8 && r < 4.0) {
            EXPECT_NEAR(m.draft_rad[v.idx()], 3.0 * kDeg, 0.05 * kDeg);
        }
    }
    EXPECT_EQ(m.undercut_area_mm2, 0.0);
    EXPECT_EQ(m.max_undercut_mm, 0.0);
    // Volumes agree with the mesh analysis of core/, and the preparation removed some.
    const auto before = analyze_mesh(prep.original), after = analyze_mesh(prep.prepared);
    EXPECT_NEAR(e->volume.original_mm3, *before.volume_mm3, 1e-6 * *before.volume_mm3);
    EXPECT_NEAR(e->volume.prepared_mm3, *after.volume_mm3, 1e-6 * *after.volume_mm3);
    EXPECT_NEAR(e->volume.remaining_fraction, *after.volume_mm3 / *before.volume_mm3, 1e-9);
    EXPECT_GT(e->volume.removed_mm3, 100.0);
    ASSERT_TRUE(e->pulp);
    EXPECT_NEAR(e->pulp->min_distance_mm, 1.4, 0.01);
    EXPECT_FALSE(e->pulp->exposed);
    EXPECT_NEAR(e->pulp->prepared_point.head<2>().norm(), 0.0, 0.2);
}

TEST(PreparationEvaluator, PulpExposureIsNegative) {
    auto p = fast_params();
    p.with_pulp = true;
    p.pulp_clearance_mm = -0.3;  // the occlusal surface cuts 0.3 mm into the pulp
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared, {}, &prep.pulp);
    ASSERT_TRUE(e) << e.error().message;
    ASSERT_TRUE(e->pulp);
    EXPECT_TRUE(e->pulp->exposed);
    EXPECT_NEAR(e->pulp->min_distance_mm, -0.3, 0.02);
}

TEST(PreparationEvaluator, UndercutWallIsMapped) {
    auto p = fast_params();
    p.convergence_rad = -4.0 * kDeg;  // walls leaning outward by 2° each: an undercut
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_NEAR(e->convergence.summary.mean, -4.0 * kDeg, 0.02 * kDeg);
    // The block-out at the foot of the wall is its height times tan 2° (≈ 3.5 mm · 0.035).
    const double wall_height =
        e->sections[0].occlusal_boundary.y() - e->sections[0].inner_turning.y();
    const double expected = wall_height * std::tan(2.0 * kDeg);
    std::printf(
        "[ undercut ] wall %.3f mm high: block-out %.4f mm expected, map max %.4f, section %.4f, "
        "area %.1f mm²\n",
        wall_height, expected, e->maps.max_undercut_mm, e->sections[0].undercut_mm,
        e->maps.undercut_area_mm2);
    EXPECT_NEAR(e->sections[0].undercut_mm, expected, 0.01);
    EXPECT_NEAR(e->maps.max_undercut_mm, expected, 0.02);
    EXPECT_GT(e->maps.undercut_area_mm2, 50.0);
    for (auto v : prep.prepared.vertices()) {
        const Eigen::Vector3d x = to_eigen(prep.prepared.point(v));
        if (x.z() > 2.0 && x.head<2>().norm() < 2.5) {
            EXPECT_EQ(e->maps.undercut_mm[v.idx()], 0.0);  // occlusal: visible
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Bad input.

TEST(PreparationEvaluator, BadInputIsAClearError) {
    const auto prep = fixtures::make_analytic_prep(fast_params());
    // Nothing prepared.
    auto same = evaluate_preparation(prep.original, prep.original);
    ASSERT_FALSE(same);
    EXPECT_EQ(same.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(same.error().message.find("nothing was prepared"), std::string::npos)
        << same.error().message;
    // Unrelated meshes: the preparation moved 3 mm sideways shares no surface with the original.
    TriMesh moved = prep.prepared;
    for (auto v : moved.vertices())
        moved.set_point(v, moved.point(v) + OpenMesh::Vec3d(3.0, 0.0, 0.0));
    auto apart = evaluate_preparation(prep.original, moved);
    ASSERT_FALSE(apart);
    EXPECT_EQ(apart.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(apart.error().message.find("belong together"), std::string::npos)
        << apart.error().message;
    // Swapped: the "preparation" is larger than the "original".
    auto swapped = evaluate_preparation(prep.prepared, prep.original);
    ASSERT_FALSE(swapped);
    EXPECT_EQ(swapped.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(swapped.error().message.find("removes material"), std::string::npos)
        << swapped.error().message;
    // Open meshes.
    TriMesh open = prep.prepared;
    open.delete_face(*open.faces_begin(), false);
    open.garbage_collection();
    auto o = evaluate_preparation(prep.original, open);
    ASSERT_FALSE(o);
    EXPECT_EQ(o.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(o.error().message.find("open"), std::string::npos);
    EXPECT_EQ(evaluate_preparation(open, prep.prepared).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(evaluate_preparation(TriMesh{}, prep.prepared).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(evaluate_preparation(prep.original, TriMesh{}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(evaluate_preparation(prep.original, fixtures::tetrahedron()).error().code,
              ErrorCode::InvalidInput);
    // A zero axis and bad options.
    EvaluateOptions zero;
    zero.axis = Axis{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    EXPECT_EQ(evaluate_preparation(prep.original, prep.prepared, zero).error().code,
              ErrorCode::InvalidInput);
    EvaluateOptions step;
    step.section_step_rad = 7.0 * kDeg;
    EXPECT_EQ(evaluate_preparation(prep.original, prep.prepared, step).error().code,
              ErrorCode::InvalidInput);
    EvaluateOptions spacing;
    spacing.occlusal_spacing_mm = 0.0;
    EXPECT_EQ(evaluate_preparation(prep.original, prep.prepared, spacing).error().code,
              ErrorCode::InvalidInput);
    EvaluateOptions manual;
    manual.inner_margin = std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}};
    EXPECT_EQ(evaluate_preparation(prep.original, prep.prepared, manual).error().code,
              ErrorCode::InvalidInput);
}

TEST(PreparationEvaluator, OcclusalReductionWithoutShoulderIsNotAFullCrownPreparation) {
    // Only the occlusal dome lowered by 1 mm, the sides untouched up to it: no shoulder, no wall.
    auto p = fast_params();
    const auto prep = fixtures::make_analytic_prep(p);
    TriMesh flat = prep.original;
    for (auto v : flat.vertices()) {
        auto x = flat.point(v);
        if (x[2] > p.side_top_mm + 1e-9) {
            x[2] = std::max(p.side_top_mm, x[2] - 1.0);
            flat.set_point(v, x);
        }
    }
    auto e = evaluate_preparation(prep.original, flat);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().code, ErrorCode::NotFound) << e.error().message;
    EXPECT_NE(e.error().message.find("shoulder"), std::string::npos);
}

TEST(PreparationEvaluator, PrecomputedEvaluatorIsReusableAndCancellable) {
    const auto prep = fixtures::make_analytic_prep(fast_params());
    auto ev = PreparationEvaluator::create(prep.original);
    ASSERT_TRUE(ev) << ev.error().message;
    EvaluateOptions two;
    two.threads = 2;
    auto a = ev->evaluate(prep.prepared);
    auto b = ev->evaluate(prep.prepared, two);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->occlusal_reduction.values,
              b->occlusal_reduction.values);  // threads do not change results
    EXPECT_EQ(a->shoulder_width.values, b->shoulder_width.values);
    std::atomic<bool> stop{true};
    Progress progress;
    progress.cancel = &stop;
    auto c = ev->evaluate(prep.prepared, {}, progress);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, ErrorCode::Cancelled);
}

}  // namespace
}  // namespace crownprep::geo
