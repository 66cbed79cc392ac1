// The preparation designer on analytic teeth (known answers to ~1e-6), its parameters and
// presets, and every bad input it must refuse with a clear message.

#include "geometry/prep/preparation_designer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/core/primitives.h"
#include "geometry/prep/prep_fixture.h"

namespace crownprep::geo {
namespace {

using testing::prep::analytic_tooth;
using testing::prep::AnalyticOutline;
using testing::prep::AnalyticTooth;

constexpr double kDeg = std::numbers::pi / 180.0;

PreparationInput input_for(const AnalyticTooth& t) {
    PreparationInput in;
    in.tooth = &t.mesh;
    in.margin = t.margin;
    in.axis = t.axis;
    return in;
}

bool message_has(const Error& e, const std::string& text) {
    return e.message.find(text) != std::string::npos;
}

void expect_valid(const PreparationDesign& d, const MeshArrays& original) {
    const auto v = testing::prep::mesh_validity(d.mesh);
    EXPECT_EQ(v.open_edges, 0u);
    EXPECT_EQ(v.nonmanifold_edges, 0u);
    EXPECT_EQ(v.misoriented_edges, 0u);
    EXPECT_EQ(v.dropped_by_openmesh, 0u);
    EXPECT_GT(v.volume_mm3, 0.0);
    EXPECT_EQ(d.face_regions.size(), d.mesh.triangles.size());
    auto si = find_self_intersections(d.mesh);
    ASSERT_TRUE(si);
    EXPECT_EQ(si->intersecting_pairs, 0u);
    const auto in = testing::prep::inside_original(d, original);
    EXPECT_EQ(in.outside, 0u) << "worst " << in.worst_outside_mm << " mm";
    EXPECT_EQ(in.crossing_pairs, 0u);
}

// ---------------------------------------------------------------------------------------------
// Parameters and presets
// ---------------------------------------------------------------------------------------------

TEST(PreparationParams, DefaultsAndPresetsAreValid) {
    EXPECT_TRUE(PreparationParams{}.validate());
    for (PreparationPreset p : all_preparation_presets()) {
        EXPECT_TRUE(preparation_preset(p).validate()) << to_string(p);
        EXPECT_EQ(preparation_preset_from_string(to_string(p)), p);
    }
    const auto a = preparation_preset(PreparationPreset::PaperStandardA);
    EXPECT_DOUBLE_EQ(a.occlusal_reduction_mm, 2.0);
    EXPECT_DOUBLE_EQ(a.shoulder_width_mm, 1.0);
    EXPECT_NEAR(a.convergence_rad, 6 * kDeg, 1e-15);
    const auto b = preparation_preset(PreparationPreset::PaperStandardB);
    EXPECT_DOUBLE_EQ(b.occlusal_reduction_mm, 1.0);
    EXPECT_DOUBLE_EQ(b.shoulder_width_mm, 0.5);
    EXPECT_NEAR(b.convergence_rad, 4 * kDeg, 1e-15);
    EXPECT_FALSE(preparation_preset_from_string("gold-foil"));
    for (MarginType t : {MarginType::Shoulder, MarginType::RoundedShoulder, MarginType::Chamfer})
        EXPECT_EQ(margin_type_from_string(to_string(t)), t);
}

TEST(PreparationParams, EachOutOfRangeFieldIsNamed) {
    struct Case {
        const char* field;
        void (*set)(PreparationParams&);
    };
    const Case cases[] = {
        {"occlusal_reduction_mm", [](PreparationParams& p) { p.occlusal_reduction_mm = 0.2; }},
        {"occlusal_reduction_mm",
         [](PreparationParams& p) { p.occlusal_reduction_mm = std::nan(""); }},
        {"shoulder_width_mm", [](PreparationParams& p) { p.shoulder_width_mm = 2.0; }},
        {"convergence_rad", [](PreparationParams& p) { p.convergence_rad = 25 * kDeg; }},
        {"convergence_rad", [](PreparationParams& p) { p.convergence_rad = 1 * kDeg; }},
        {"shoulder_radius_mm",
         [](PreparationParams& p) {
             p.margin_type = MarginType::RoundedShoulder;
             p.shoulder_radius_mm = 0.0;
         }},
        {"shoulder_radius_mm",
         [](PreparationParams& p) {  // wider than the ledge
             p.margin_type = MarginType::RoundedShoulder;
             p.shoulder_width_mm = 0.5;
             p.shoulder_radius_mm = 1.0;
         }},
        {"line_angle_radius_mm", [](PreparationParams& p) { p.line_angle_radius_mm = -0.1; }},
        {"margin_height_mm", [](PreparationParams& p) { p.margin_height_mm = 3.0; }},
        {"fissure_smoothing_mm", [](PreparationParams& p) { p.fissure_smoothing_mm = 2.0; }},
    };
    for (const Case& c : cases) {
        PreparationParams p;
        c.set(p);
        auto r = p.validate();
        ASSERT_FALSE(r) << c.field;
        EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
        EXPECT_TRUE(message_has(r.error(), c.field)) << r.error().message;
    }
}

// ---------------------------------------------------------------------------------------------
// Analytic teeth: exact answers
// ---------------------------------------------------------------------------------------------

struct AnalyticCase {
    AnalyticOutline outline;
    PreparationPreset preset;
};

class PreparationAnalytic : public ::testing::TestWithParam<AnalyticCase> {};

TEST_P(PreparationAnalytic, ExactWidthConvergenceAndDepth) {
    const AnalyticCase c = GetParam();
    const AnalyticTooth tooth = analytic_tooth(c.outline);
    PreparationParams p = preparation_preset(c.preset);
    p.fissure_smoothing_mm = 0.0;
    auto d = design_preparation(input_for(tooth), p);
    ASSERT_TRUE(d) << d.error().message;
    const MeshArrays original = to_arrays(tooth.mesh);
    expect_valid(*d, original);
    // The root keeps the margin ring: the margin is the input ring, vertex for vertex.
    ASSERT_EQ(d->margin_loop.size(), tooth.margin.size());
    for (const auto& m : d->margin_loop) EXPECT_NEAR(m.z(), 0.0, 1e-12);

    const TriangleBvh bvh(original);
    const auto depth = testing::prep::occlusal_depth_errors(*d, bvh, p.occlusal_reduction_mm, 3000);
    EXPECT_LT(depth.max_abs, 1e-9);
    // Sections through margin points along the exact outline normals, where the outline is one
    // circle or line over the design's normal window (all of the circle; the rectangle away from
    // its four side-arc junctions; none of the superellipse).
    testing::prep::SectionOptions so;
    so.exact_normals = &tooth.normal;
    so.exact_points = &tooth.margin;
    so.exact_mask = &tooth.exact;
    so.exact_stride = 4;
    const auto exact = testing::prep::measure_sections(*d, so);
    EXPECT_EQ(exact.sections_skipped, 0u);
    if (c.outline != AnalyticOutline::Superellipse) {
        EXPECT_GE(exact.sections_used, 40u);
    }
    EXPECT_LT(exact.width.max_abs, 1e-6);
    EXPECT_LT(exact.convergence.max_abs, 1e-6);
    // Sections at 36 azimuths with the outline normal estimated by PCA (the sample's method).
    // The rounded rectangle's 2 mm corner arcs meet its sides with a jump in curvature; there the
    // PCA normal and the design's ±0.5 mm least-squares normal differ by ~2° (a 0.6 µm width
    // difference), so sections on those arcs and within 0.6 mm of them are skipped as corners
    // (2.1 > their radius): the sides alone are measured.
    testing::prep::SectionOptions pca_opt;
    if (c.outline == AnalyticOutline::RoundedRect) {
        pca_opt.min_outline_radius_mm = 2.1;
        pca_opt.corner_reach_mm = 0.6;
    }
    const auto pca = testing::prep::measure_sections(*d, pca_opt);
    EXPECT_GT(pca.sections_used, c.outline == AnalyticOutline::RoundedRect ? 10u : 30u);
    EXPECT_LT(pca.width.max_abs, 5e-4);
    EXPECT_LT(pca.convergence.max_abs, 0.05 * kDeg);
    std::printf(
        "[ analytic %-10s %-8s ] depth max %.1e | exact sections: width %.1e, conv %.1e deg | "
        "PCA sections: width %.1e mm, conv %.1e deg, opposite %.1e deg | %zu triangles\n",
        c.outline == AnalyticOutline::Circle        ? "circle"
        : c.outline == AnalyticOutline::RoundedRect ? "round-rect"
                                                    : "superellipse",
        to_string(c.preset), depth.max_abs, exact.width.max_abs, exact.convergence.max_abs / kDeg,
        pca.width.max_abs, pca.convergence.max_abs / kDeg, pca.opposite_total.max_abs / kDeg,
        d->mesh.triangles.size());
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, PreparationAnalytic,
    ::testing::Values(
        AnalyticCase{AnalyticOutline::Circle, PreparationPreset::PaperStandardA},
        AnalyticCase{AnalyticOutline::Circle, PreparationPreset::PaperStandardB},
        AnalyticCase{AnalyticOutline::RoundedRect, PreparationPreset::PaperStandardA},
        AnalyticCase{AnalyticOutline::RoundedRect, PreparationPreset::PaperStandardB},
        AnalyticCase{AnalyticOutline::Superellipse, PreparationPreset::PaperStandardA},
        AnalyticCase{AnalyticOutline::Superellipse, PreparationPreset::PaperStandardB}));

/// Kasa least-squares circle through 2D points: centre and radius.
void fit_circle(const std::vector<Eigen::Vector2d>& p, Eigen::Vector2d& centre, double& radius) {
    Eigen::MatrixXd A(static_cast<Eigen::Index>(p.size()), 3);
    Eigen::VectorXd b(static_cast<Eigen::Index>(p.size()));
    for (std::size_t i = 0; i < p.size(); ++i) {
        A.row(static_cast<Eigen::Index>(i)) << 2 * p[i].x(), 2 * p[i].y(), 1.0;
        b[static_cast<Eigen::Index>(i)] = p[i].squaredNorm();
    }
    const Eigen::Vector3d x = A.colPivHouseholderQr().solve(b);
    centre = x.head<2>();
    radius = std::sqrt(x[2] + centre.squaredNorm());
}

/// Section points (s outward from the margin point, h up) of one region through margin point i of
/// the analytic circle tooth (exact radial normals).
std::vector<Eigen::Vector2d> section_points(const PreparationDesign& d, const Eigen::Vector3d& M,
                                            const Eigen::Vector3d& n, PrepRegion region) {
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ(), t = z.cross(n);
    std::vector<Eigen::Vector2d> out;
    for (std::size_t f = 0; f < d.mesh.triangles.size(); ++f) {
        if (d.face_regions[f] != region) continue;
        const auto& tri = d.mesh.triangles[f];
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3d a = d.mesh.positions[tri[static_cast<std::size_t>(k)]];
            const Eigen::Vector3d b = d.mesh.positions[tri[static_cast<std::size_t>((k + 1) % 3)]];
            const double da = (a - M).dot(t), db = (b - M).dot(t);
            if ((da < 0) == (db < 0)) continue;
            const Eigen::Vector3d p = a + da / (da - db) * (b - a);
            const Eigen::Vector2d sh((p - M).dot(n), (p - M).dot(z));
            if (sh.x() < -4 || sh.x() > 0.3) continue;
            out.push_back(sh);
        }
    }
    return out;
}

TEST(PreparationAnalytic, ChamferAndRoundedShoulderProfiles) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle);
    const MeshArrays original = to_arrays(tooth.mesh);
    for (MarginType type : {MarginType::Chamfer, MarginType::RoundedShoulder}) {
        PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
        p.margin_type = type;
        p.shoulder_radius_mm = 0.6;
        p.fissure_smoothing_mm = 0.0;
        auto d = design_preparation(input_for(tooth), p);
        ASSERT_TRUE(d) << d.error().message;
        expect_valid(*d, original);
        testing::prep::SectionOptions so;
        so.exact_normals = &tooth.normal;
        so.exact_points = &tooth.margin;
        so.trim_mm = 0.05;
        const auto s = testing::prep::measure_sections(*d, so);
        EXPECT_EQ(s.sections_skipped, 0u);
        EXPECT_LT(s.width.max_abs, 1e-6) << to_string(type);  // the virtual sharp corner
        EXPECT_LT(s.convergence.max_abs, 1e-6) << to_string(type);
        // The arc: a circle tangent to the margin's horizontal plane and to the wall line.
        const double beta = 0.5 * p.convergence_rad;
        const Eigen::Vector3d M = tooth.margin[0];
        const Eigen::Vector3d n(tooth.normal[0].x(), tooth.normal[0].y(), 0.0);
        std::vector<Eigen::Vector2d> arc;
        for (const auto& q : section_points(*d, M, n, PrepRegion::Shoulder))
            if (q.y() > 1e-6) arc.push_back(q);
        ASSERT_GE(arc.size(), 4u);
        Eigen::Vector2d c;
        double rho = 0;
        fit_circle(arc, c, rho);
        const double expected =
            type == MarginType::Chamfer
                ? p.shoulder_width_mm / std::tan(std::numbers::pi / 4 - beta / 2)
                : p.shoulder_radius_mm;
        EXPECT_NEAR(rho, expected, 3e-3) << to_string(type);
        EXPECT_NEAR(c.y(), rho, 3e-3) << "tangent to the horizontal plane through the margin";
        // Distance from the centre to the wall line through the virtual corner (-w, 0).
        const Eigen::Vector2d wall_dir(-std::sin(beta), std::cos(beta));
        const Eigen::Vector2d rel = c - Eigen::Vector2d(-p.shoulder_width_mm, 0.0);
        EXPECT_NEAR(std::abs(rel.x() * wall_dir.y() - rel.y() * wall_dir.x()), rho, 3e-3)
            << "tangent to the wall";
        if (type == MarginType::Chamfer) {
            EXPECT_NEAR(c.x(), 0.0, 3e-3) << "a chamfer starts at the margin";
        }
    }
}

TEST(PreparationAnalytic, LineAngleRounding) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle);
    const MeshArrays original = to_arrays(tooth.mesh);
    PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
    p.line_angle_radius_mm = 0.5;
    p.fissure_smoothing_mm = 0.0;
    auto d = design_preparation(input_for(tooth), p);
    ASSERT_TRUE(d) << d.error().message;
    expect_valid(*d, original);
    testing::prep::SectionOptions so;
    so.exact_normals = &tooth.normal;
    so.exact_points = &tooth.margin;
    so.line_angle_radius_mm = p.line_angle_radius_mm;
    const auto s = testing::prep::measure_sections(*d, so);
    EXPECT_LT(s.width.max_abs, 1e-6);
    EXPECT_LT(s.convergence.max_abs, 1e-6);
    // The rounding: axial section points off the wall line, on a circle of the radius.
    const Eigen::Vector3d M = tooth.margin[0];
    const Eigen::Vector3d n(tooth.normal[0].x(), tooth.normal[0].y(), 0.0);
    const double beta = 0.5 * p.convergence_rad;
    std::vector<Eigen::Vector2d> arc;
    for (const auto& q : section_points(*d, M, n, PrepRegion::Axial)) {
        const double off_wall =
            (q.x() + p.shoulder_width_mm + q.y() * std::tan(beta)) * std::cos(beta);
        if (off_wall < -1e-4) arc.push_back(q);  // inside the wall line: the rounding
    }
    ASSERT_GE(arc.size(), 4u);
    Eigen::Vector2d c;
    double rho = 0;
    fit_circle(arc, c, rho);
    EXPECT_NEAR(rho, p.line_angle_radius_mm, 0.01);
    // Depth is exact where the cap is; the cap is smaller than without the rounding.
    const TriangleBvh bvh(original);
    EXPECT_LT(testing::prep::occlusal_depth_errors(*d, bvh, p.occlusal_reduction_mm).max_abs, 1e-9);
    p.line_angle_radius_mm = 0.0;
    auto sharp = design_preparation(input_for(tooth), p);
    ASSERT_TRUE(sharp);
    EXPECT_LT(d->figures.occlusal_area_mm2, sharp->figures.occlusal_area_mm2);
    EXPECT_GT(d->figures.removed_volume_mm3, sharp->figures.removed_volume_mm3);
}

TEST(PreparationAnalytic, MarginHeightMovesTheMarginAlongTheAxis) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::RoundedRect);
    auto designer = PreparationDesigner::create(input_for(tooth));
    ASSERT_TRUE(designer) << designer.error().message;
    const MeshArrays original = to_arrays(tooth.mesh);
    for (double h : {1.0, -0.75, 0.0, 1.0}) {  // 1.0 twice: the second comes from the cache
        PreparationParams p = preparation_preset(PreparationPreset::PaperStandardB);
        p.margin_height_mm = h;
        p.fissure_smoothing_mm = 0.0;
        auto d = designer->design(p);
        ASSERT_TRUE(d) << d.error().message;
        for (const auto& m : d->margin_loop) EXPECT_NEAR(m.z(), h, 1e-9);
        expect_valid(*d, original);
        const auto s = testing::prep::measure_sections(*d);
        EXPECT_LT(s.width.max_abs, 5e-4) << h;
        EXPECT_LT(s.convergence.max_abs, 0.05 * kDeg) << h;
    }
}

TEST(PreparationAnalytic, FissureSmoothingMovesTheCapAndStaysValid) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle);
    const MeshArrays original = to_arrays(tooth.mesh);
    PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
    p.fissure_smoothing_mm = 0.3;
    auto d = design_preparation(input_for(tooth), p);
    ASSERT_TRUE(d) << d.error().message;
    expect_valid(*d, original);
    const TriangleBvh bvh(original);
    const auto depth = testing::prep::occlusal_depth_errors(*d, bvh, p.occlusal_reduction_mm);
    // A smooth dome barely changes; the design reports the shift it made.
    EXPECT_LT(depth.max_abs, 0.02);
    EXPECT_NEAR(d->figures.smoothing_max_shift_mm, depth.max_abs, 0.005);
}

TEST(PreparationAnalytic, RedesignIsDeterministic) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::RoundedRect);
    auto designer = PreparationDesigner::create(input_for(tooth));
    ASSERT_TRUE(designer);
    const auto a = preparation_preset(PreparationPreset::PaperStandardA);
    const auto b = preparation_preset(PreparationPreset::PaperStandardB);
    auto d1 = designer->design(a);
    auto d2 = designer->design(b);
    auto d3 = designer->design(a);
    ASSERT_TRUE(d1 && d2 && d3);
    ASSERT_EQ(d1->mesh.positions.size(), d3->mesh.positions.size());
    ASSERT_EQ(d1->mesh.triangles, d3->mesh.triangles);
    for (std::size_t v = 0; v < d1->mesh.positions.size(); ++v)
        ASSERT_EQ(d1->mesh.positions[v], d3->mesh.positions[v]);
    EXPECT_NE(d1->mesh.positions.size(), d2->mesh.positions.size());
}

// ---------------------------------------------------------------------------------------------
// Pulp
// ---------------------------------------------------------------------------------------------

TEST(PreparationPulp, ThicknessWarningAndRefusal) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle);
    // Dome top at z = 5; a 2 mm reduction puts the cap centre at z = 3.
    PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
    p.fissure_smoothing_mm = 0.0;
    struct Case {
        double centre_z;
        bool refused, warned;
        double thickness;  // expected minimum (a sphere of radius 1 under the cap centre)
    };
    for (const Case& c :
         {Case{0.5, false, false, 1.5}, Case{1.6, false, true, 0.4}, Case{2.5, true, true, 0.0}}) {
        MeshArrays pulp = make_icosphere(4, 1.0);
        for (auto& q : pulp.positions) q.z() += c.centre_z;
        const TriMesh pulp_mesh = *build_trimesh(pulp);
        PreparationInput in = input_for(tooth);
        in.pulp = &pulp_mesh;
        in.mesial_direction = Eigen::Vector3d::UnitX();
        in.lingual_direction = Eigen::Vector3d::UnitY();
        auto d = design_preparation(in, p);
        if (c.refused) {
            ASSERT_FALSE(d);
            EXPECT_EQ(d.error().code, ErrorCode::InvalidInput);
            EXPECT_TRUE(message_has(d.error(), "opens the pulp")) << d.error().message;
            EXPECT_TRUE(message_has(d.error(), "pulp horn")) << d.error().message;
            continue;
        }
        ASSERT_TRUE(d) << d.error().message;
        ASSERT_TRUE(d->pulp);
        // The cap over the sphere's top is flat-ish (dome curvature): the nearest point is under
        // it.
        const double cap_z = 3.0 + 2.0 - p.occlusal_reduction_mm;
        EXPECT_NEAR(d->pulp->min_thickness_mm, cap_z - (c.centre_z + 1.0), 0.02);
        EXPECT_EQ(d->pulp->region, PrepRegion::Occlusal);
        EXPECT_EQ(d->pulp->per_vertex_mm.size(), d->mesh.positions.size());
        EXPECT_EQ(!d->report.warnings.empty(), c.warned);
        if (c.warned) {
            EXPECT_GT(d->pulp->vertices_below_warning, 0u);
            EXPECT_NE(d->report.warnings[0].find("pulp horn"), std::string::npos)
                << d->report.warnings[0];
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------------

TEST(PreparationBadInput, MissingOrBrokenMeshes) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle, 128);
    PreparationInput in = input_for(tooth);
    in.tooth = nullptr;
    EXPECT_EQ(PreparationDesigner::create(in).error().code, ErrorCode::InvalidInput);
    const TriMesh empty;
    in.tooth = &empty;
    EXPECT_EQ(PreparationDesigner::create(in).error().code, ErrorCode::InvalidInput);
    // Open: one face removed.
    MeshArrays a = to_arrays(tooth.mesh);
    a.triangles.pop_back();
    const TriMesh open = *build_trimesh(a);
    in.tooth = &open;
    auto r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
    EXPECT_TRUE(message_has(r.error(), "closed")) << r.error().message;
    // Inside out.
    MeshArrays f = to_arrays(tooth.mesh);
    for (auto& t : f.triangles) std::swap(t[1], t[2]);
    const TriMesh flipped = *build_trimesh(f);
    in.tooth = &flipped;
    r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "inside out")) << r.error().message;
    // A single triangle: degenerate, no crash.
    const TriMesh one = *build_trimesh(MeshArrays{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}});
    in.tooth = &one;
    EXPECT_EQ(PreparationDesigner::create(in).error().code, ErrorCode::InvalidInput);
    // An open pulp.
    in.tooth = &tooth.mesh;
    MeshArrays pa = make_icosphere(2, 1.0);
    pa.triangles.pop_back();
    const TriMesh pulp = *build_trimesh(pa);
    in.pulp = &pulp;
    r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "pulp")) << r.error().message;
}

TEST(PreparationBadInput, BadMargins) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle, 128);
    PreparationInput in = input_for(tooth);
    in.margin.resize(2);
    EXPECT_EQ(PreparationDesigner::create(in).error().code, ErrorCode::InvalidInput);
    in = input_for(tooth);
    in.margin[5].x() = std::nan("");
    EXPECT_TRUE(message_has(PreparationDesigner::create(in).error(), "not finite"));
    // Off the surface: the loop pushed 2 mm outward.
    in = input_for(tooth);
    for (auto& m : in.margin) m.head<2>() *= 1.4;
    auto r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "off the tooth surface")) << r.error().message;
    // Not closed: half of the loop.
    in = input_for(tooth);
    in.margin.resize(in.margin.size() / 2);
    r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
    EXPECT_TRUE(message_has(r.error(), "close")) << r.error().message;
}

TEST(PreparationBadInput, BadAxes) {
    const AnalyticTooth tooth = analytic_tooth(AnalyticOutline::Circle, 128);
    PreparationInput in = input_for(tooth);
    in.axis.direction = Eigen::Vector3d::Zero();
    EXPECT_EQ(PreparationDesigner::create(in).error().code, ErrorCode::InvalidInput);
    in = input_for(tooth);
    in.axis.origin = Eigen::Vector3d(20, 0, 0);  // beside the tooth
    auto r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "does not pass through the margin")) << r.error().message;
    in = input_for(tooth);
    in.axis.direction = Eigen::Vector3d(1, 0, 0.05);  // lying in the margin's plane
    r = PreparationDesigner::create(in);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
}

TEST(PreparationBadInput, ImpossibleDesignsAreRefusedAndTheDesignerStaysUsable) {
    // A slim tooth (radius 1.5): a 1.5 mm shoulder leaves nothing inside.
    const AnalyticTooth slim = analytic_tooth(AnalyticOutline::Circle, 128, 0.3);
    auto ds = PreparationDesigner::create(input_for(slim));
    ASSERT_TRUE(ds) << ds.error().message;
    PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
    p.shoulder_width_mm = 1.5;
    auto r = ds->design(p);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
    EXPECT_TRUE(message_has(r.error(), "wider than the tooth allows")) << r.error().message;
    p.shoulder_width_mm = 0.3;
    auto ok = ds->design(p);
    EXPECT_TRUE(ok) << "a feasible design after a refused one: " << (ok ? "" : ok.error().message);

    // A short crown (wall top 0.5 mm above the margin): a 3 mm reduction meets the shoulder.
    const AnalyticTooth stub = analytic_tooth(AnalyticOutline::Circle, 128, 1.0, 0.5);
    auto dt = PreparationDesigner::create(input_for(stub));
    ASSERT_TRUE(dt) << dt.error().message;
    p = preparation_preset(PreparationPreset::PaperStandardA);
    p.occlusal_reduction_mm = 3.0;
    r = dt->design(p);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "abutment too short")) << r.error().message;
    // Roundings that do not fit a short wall.
    p.occlusal_reduction_mm = 1.0;
    p.margin_type = MarginType::RoundedShoulder;
    p.shoulder_radius_mm = 1.0;
    p.line_angle_radius_mm = 1.5;
    r = dt->design(p);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "roundings do not fit")) << r.error().message;
    // Parameters out of range reach design() too.
    p = PreparationParams{};
    p.convergence_rad = 0.0;
    r = dt->design(p);
    ASSERT_FALSE(r);
    EXPECT_TRUE(message_has(r.error(), "convergence_rad")) << r.error().message;
}

}  // namespace
}  // namespace crownprep::geo
