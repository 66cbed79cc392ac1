// The preparation design on the built-in sample molars (both paper standards across seeds, the
// material presets, margin heights, fissure smoothing, pulp clearance) and on real human lower
// molar crowns, measured by the independent evaluation of prep_fixture.h.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/prep/prep_fixture.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

using testing::prep::ErrorStats;

constexpr double kDeg = std::numbers::pi / 180.0;
// Targets: below the paper's mean errors (0.0096 mm, 0.0006 mm, 0.12°).
constexpr double kDepthTargetMm = 0.005, kWidthTargetMm = 0.0005,
                 kConvergenceTargetRad = 0.05 * kDeg;

struct Case {
    MolarAnatomy anatomy;
    MeshArrays original;
    std::unique_ptr<TriangleBvh> bvh;
    std::unique_ptr<PreparationDesigner> designer;
};

PreparationInput sample_input(const MolarAnatomy& a, bool with_pulp) {
    PreparationInput in;
    in.tooth = &a.tooth;
    in.margin = a.gingival_margin;
    in.axis.origin = a.axis_origin;
    in.axis.direction = a.axis_direction;
    if (with_pulp) in.pulp = &a.pulp;
    in.mesial_direction = a.local_to_scan.linear() * Eigen::Vector3d::UnitX();
    in.lingual_direction = a.local_to_scan.linear() * Eigen::Vector3d::UnitY();
    return in;
}

/// The sample of `seed` with its designer (pulp included), built once per process.
Case& sample_case(int seed) {
    static std::map<int, std::unique_ptr<Case>> cache;
    auto& slot = cache[seed];
    if (!slot) {
        auto a = make_molar(molar_params_from_seed(static_cast<std::uint64_t>(seed)));
        EXPECT_TRUE(a) << a.error().message;
        slot = std::make_unique<Case>();
        if (!a) return *slot;
        slot->anatomy = std::move(*a);
        slot->original = to_arrays(slot->anatomy.tooth);
        slot->bvh = std::make_unique<TriangleBvh>(slot->original);
        auto d = PreparationDesigner::create(sample_input(slot->anatomy, true));
        EXPECT_TRUE(d) << "seed " << seed << ": " << d.error().message;
        if (d) slot->designer = std::make_unique<PreparationDesigner>(std::move(*d));
    }
    return *slot;
}

/// Validity of one design; adds failures to the test.
void expect_valid(const PreparationDesign& d, const MeshArrays& original, const std::string& what) {
    const auto v = testing::prep::mesh_validity(d.mesh);
    EXPECT_EQ(v.open_edges, 0u) << what;
    EXPECT_EQ(v.nonmanifold_edges, 0u) << what;
    EXPECT_EQ(v.misoriented_edges, 0u) << what;
    EXPECT_EQ(v.dropped_by_openmesh, 0u) << what;
    EXPECT_GT(v.volume_mm3, 0.0) << what;
    auto si = find_self_intersections(d.mesh);
    ASSERT_TRUE(si) << what;
    EXPECT_EQ(si->intersecting_pairs, 0u) << what;
    const auto in = testing::prep::inside_original(d, original);
    EXPECT_EQ(in.outside, 0u) << what << ": worst " << in.worst_outside_mm << " mm";
    EXPECT_EQ(in.crossing_pairs, 0u) << what;
}

struct Tally {
    ErrorStats depth, width, convergence, opposite;
    std::size_t designs = 0;
};

void measure(const PreparationDesign& d, const TriangleBvh& original, Tally& t, const char* label,
             std::size_t min_sections = 30) {
    const auto depth =
        testing::prep::occlusal_depth_errors(d, original, d.params.occlusal_reduction_mm);
    testing::prep::SectionOptions so;
    so.line_angle_radius_mm = d.params.line_angle_radius_mm;
    const auto s = testing::prep::measure_sections(d, so);
    EXPECT_GE(s.sections_used, min_sections) << label;
    EXPECT_GE(s.sections_used + s.sections_at_corners, 34u) << label;
    t.depth.merge(depth);
    t.width.merge(s.width);
    t.convergence.merge(s.convergence);
    t.opposite.merge(s.opposite_total);
    ++t.designs;
    std::printf(
        "[ %-24s ] depth %.1e/%.1e mm | width %.1e/%.1e mm | convergence %.1e/%.1e deg | "
        "opposite %.1e deg | %zu sections (%zu at sharp corners) | %zu triangles, %zu generators\n",
        label, depth.max_abs, depth.mean(), s.width.max_abs, s.width.mean(),
        s.convergence.max_abs / kDeg, s.convergence.mean() / kDeg, s.opposite_total.max_abs / kDeg,
        s.sections_used, s.sections_at_corners, d.mesh.triangles.size(), d.figures.generators);
}

void print_tally(const char* what, const Tally& t) {
    std::printf(
        "[ %-24s ] %zu designs: depth max %.2e mean %.2e mm | width max %.2e mean %.2e mm | "
        "convergence "
        "max %.3f mean %.4f deg (opposite walls max %.3f deg)\n",
        what, t.designs, t.depth.max_abs, t.depth.mean(), t.width.max_abs, t.width.mean(),
        t.convergence.max_abs / kDeg, t.convergence.mean() / kDeg, t.opposite.max_abs / kDeg);
}

void expect_targets(const Tally& t, const char* what, double width_target_mm = kWidthTargetMm) {
    EXPECT_LT(t.depth.max_abs, kDepthTargetMm) << what;
    EXPECT_LT(t.width.max_abs, width_target_mm) << what;
    EXPECT_LT(t.convergence.max_abs, kConvergenceTargetRad) << what;
}

void sweep(int seeds) {
    Tally tally[2];
    const PreparationPreset standards[2] = {PreparationPreset::PaperStandardA,
                                            PreparationPreset::PaperStandardB};
    for (int seed = 1; seed <= seeds; ++seed) {
        Case& c = sample_case(seed);
        ASSERT_TRUE(c.designer) << "seed " << seed;
        for (int k = 0; k < 2; ++k) {
            PreparationParams p = preparation_preset(standards[k]);
            p.fissure_smoothing_mm =
                0.0;  // the exact construction; the smoothing is measured below
            auto d = c.designer->design(p);
            const std::string label =
                "seed " + std::to_string(seed) + " " + to_string(standards[k]);
            ASSERT_TRUE(d) << label << ": " << d.error().message;
            expect_valid(*d, c.original, label);
            measure(*d, *c.bvh, tally[k], label.c_str());
        }
    }
    print_tally("sample, paper-a", tally[0]);
    print_tally("sample, paper-b", tally[1]);
    expect_targets(tally[0], "paper-a");
    expect_targets(tally[1], "paper-b");
}

int seeds_from_env(int fallback) {
    const char* e = std::getenv("CROWNPREP_PREP_SEEDS");
    const int n = e ? std::atoi(e) : 0;
    return n > 0 ? n : fallback;
}

TEST(PreparationSample, BothStandardsAcrossSeeds) {
    sweep(seeds_from_env(5));
}

// The full 20-seed sweep of the issue (~3 min on 2 cores): --gtest_also_run_disabled_tests.
TEST(PreparationSample, DISABLED_BothStandardsTwentySeeds) {
    sweep(20);
}

TEST(PreparationSample, DefaultFissureSmoothingStaysWithinThePapersDepthError) {
    // The default smoothing flattens fissures and pits; the depth then deviates from the reduction
    // by the smoothing's shift. It must stay within the paper's figures (mean 0.0096, max 0.089).
    Tally t;
    for (int seed = 1; seed <= 3; ++seed) {
        Case& c = sample_case(seed);
        ASSERT_TRUE(c.designer);
        for (PreparationPreset s :
             {PreparationPreset::PaperStandardA, PreparationPreset::PaperStandardB}) {
            const PreparationParams p = preparation_preset(s);
            auto d = c.designer->design(p);
            ASSERT_TRUE(d) << d.error().message;
            const std::string label = "smoothed seed " + std::to_string(seed) + " " + to_string(s);
            expect_valid(*d, c.original, label);
            measure(*d, *c.bvh, t, label.c_str());
            EXPECT_NEAR(d->figures.smoothing_max_shift_mm, 0.0, 0.089);
        }
    }
    print_tally("default smoothing", t);
    EXPECT_LT(t.depth.mean(), 0.0096);
    EXPECT_LT(t.depth.max_abs, 0.089);
    EXPECT_LT(t.width.max_abs, kWidthTargetMm);
    EXPECT_LT(t.convergence.max_abs, kConvergenceTargetRad);
    // The smoothing's depth error against its strength (seed 1, paper-a), for the record.
    Case& c = sample_case(1);
    for (double sigma : {0.05, 0.1, 0.15, 0.2, 0.3, 0.5}) {
        PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
        p.fissure_smoothing_mm = sigma;
        auto d = c.designer->design(p);
        ASSERT_TRUE(d) << d.error().message;
        const auto e = testing::prep::occlusal_depth_errors(*d, *c.bvh, p.occlusal_reduction_mm);
        std::printf("[ fissure smoothing %.2f  ] depth error max %.4f mean %.4f mm\n", sigma,
                    e.max_abs, e.mean());
    }
}

TEST(PreparationSample, MaterialPresetsAndMarginHeights) {
    Case& c = sample_case(1);
    ASSERT_TRUE(c.designer);
    Tally t;
    for (PreparationPreset s : all_preparation_presets()) {
        PreparationParams p = preparation_preset(s);
        p.fissure_smoothing_mm = 0.0;
        auto d = c.designer->design(p);
        ASSERT_TRUE(d) << to_string(s) << ": " << d.error().message;
        expect_valid(*d, c.original, to_string(s));
        measure(*d, *c.bvh, t, to_string(s));
        const auto& f = d->figures;
        EXPECT_NEAR(f.original_volume_mm3 - f.prepared_volume_mm3, f.removed_volume_mm3, 1e-6);
        EXPECT_GT(f.removed_volume_mm3, 0.0);
        std::printf(
            "[ %-24s ] abutment %.2f-%.2f mm, straight wall >= %.2f mm, occlusal %.1f mm², "
            "removed %.1f of %.1f mm³\n",
            to_string(s), f.min_abutment_height_mm, f.max_abutment_height_mm, f.min_wall_height_mm,
            f.occlusal_area_mm2, f.removed_volume_mm3, f.original_volume_mm3);
    }
    expect_targets(t, "materials");
    // +2 mm with the 1 mm reduction: with 2 mm the distal abutment would be 0 mm (refused).
    for (double h : {-1.0, 1.0, 2.0}) {
        PreparationParams p = preparation_preset(h > 1.5 ? PreparationPreset::PaperStandardB
                                                         : PreparationPreset::PaperStandardA);
        p.margin_height_mm = h;
        p.fissure_smoothing_mm = 0.0;
        auto d = c.designer->design(p);
        const std::string label = "margin height " + std::to_string(h);
        ASSERT_TRUE(d) << label << ": " << d.error().message;
        expect_valid(*d, c.original, label);
        // The new margin lies h above the given one along the axis (on average: it follows the
        // surface, and the cut snaps to the mesh).
        const Eigen::Vector3d z = c.anatomy.axis_direction.normalized();
        double mean_new = 0, mean_old = 0;
        for (const auto& m : d->margin_loop) mean_new += m.dot(z);
        for (const auto& m : c.anatomy.gingival_margin) mean_old += m.dot(z);
        mean_new /= static_cast<double>(d->margin_loop.size());
        mean_old /= static_cast<double>(c.anatomy.gingival_margin.size());
        EXPECT_NEAR(mean_new - mean_old, h, 0.05) << label;
        Tally th;
        // A subgingival margin runs lower where the outline has tighter corners: fewer of the
        // 36 sections are away from them.
        measure(*d, *c.bvh, th, label.c_str(), 24);
        expect_targets(th, label.c_str());
    }
}

TEST(PreparationSample, PulpClearanceAgainstABruteForceDistance) {
    Case& c = sample_case(1);
    ASSERT_TRUE(c.designer);
    const TriangleBvh pulp(c.anatomy.pulp);
    for (double r : {1.0, 2.0, 3.0}) {
        PreparationParams p = preparation_preset(PreparationPreset::PaperStandardA);
        p.occlusal_reduction_mm = r;
        auto d = c.designer->design(p);
        if (!d) {
            // Only a design that opens the pulp may be refused, and it says where.
            EXPECT_NE(d.error().message.find("opens the pulp"), std::string::npos)
                << d.error().message;
            std::printf("[ pulp, reduction %.1f mm   ] refused: %s\n", r,
                        d.error().message.c_str());
            continue;
        }
        ASSERT_TRUE(d->pulp);
        // Brute force over the prepared crown's vertices: distance to the pulp surface.
        double brute = 1e300;
        for (std::size_t f = 0; f < d->mesh.triangles.size(); ++f) {
            if (d->face_regions[f] == PrepRegion::Root) continue;
            for (auto v : d->mesh.triangles[f])
                brute = std::min(brute, pulp.closest_point(d->mesh.positions[v])->distance);
        }
        EXPECT_LE(d->pulp->min_thickness_mm, brute + 1e-9) << r;
        EXPECT_NEAR(d->pulp->min_thickness_mm, brute, 0.05) << r;
        EXPECT_FALSE(d->pulp->place.empty());
        EXPECT_EQ(d->pulp->per_vertex_mm.size(), d->mesh.positions.size());
        std::printf(
            "[ pulp, reduction %.1f mm   ] remaining dentine %.3f mm (brute force over vertices "
            "%.3f) at the %s; "
            "%zu vertices below %.1f mm\n",
            r, d->pulp->min_thickness_mm, brute, d->pulp->place.c_str(),
            d->pulp->vertices_below_warning, d->pulp->warning_threshold_mm);
    }
}

TEST(PreparationRealCrowns, BothStandardsOnHumanLowerMolars) {
    const char* names[] = {"Ref_Mesh_Tag=0_FDI=36.obj", "Ref_Mesh_Tag=0_FDI=46.obj",
                           "Ref_Mesh_Tag=1_FDI=36.obj", "Ref_Mesh_Tag=1_FDI=46.obj"};
    const auto dir = fixtures::shared_data("sjtu_teethrecon/per_tooth");
    if (!std::filesystem::exists(dir))
        GTEST_SKIP() << "real crowns not found at " << dir << " (../shared/data absent)";
    Tally tally[2];
    for (const char* name : names) {
        auto crown = testing::prep::load_real_crown(dir / name);
        ASSERT_TRUE(crown) << name << ": " << crown.error().message;
        PreparationInput in;
        in.tooth = &crown->mesh;
        in.margin = crown->margin;
        in.axis = crown->axis;
        auto designer = PreparationDesigner::create(in);
        ASSERT_TRUE(designer) << name << ": " << designer.error().message;
        const MeshArrays original = to_arrays(crown->mesh);
        const TriangleBvh bvh(original);
        int k = 0;
        for (PreparationPreset s :
             {PreparationPreset::PaperStandardA, PreparationPreset::PaperStandardB}) {
            PreparationParams p = preparation_preset(s);
            p.fissure_smoothing_mm = 0.0;
            auto d = designer->design(p);
            const std::string label = std::string(name).substr(9, 14) + " " + to_string(s);
            ASSERT_TRUE(d) << label << ": " << d.error().message;
            expect_valid(*d, original, label);
            // Real crowns cut 1.5 mm above the cervical end have sharp outline corners; sections
            // near them are not measured (see SectionOptions::min_outline_radius_mm).
            measure(*d, bvh, tally[k++], label.c_str(), 8);
        }
    }
    print_tally("real crowns, paper-a", tally[0]);
    print_tally("real crowns, paper-b", tally[1]);
    // The real crowns are a 0.42 mm grid: the margin is a polygon with 0.4 mm sides whose
    // direction jumps by several degrees at each vertex, so "perpendicular to the outline" (the
    // test's own normal vs the design's least-squares one) differs by up to ~3 deg, i.e. a width
    // difference of w(1/cos - 1) ~ 1 µm. The sample's 0.1 mm margin holds 0.5 µm.
    constexpr double kRealWidthTargetMm = 0.002;
    expect_targets(tally[0], "real paper-a", kRealWidthTargetMm);
    expect_targets(tally[1], "real paper-b", kRealWidthTargetMm);
}

}  // namespace
}  // namespace crownprep::geo
