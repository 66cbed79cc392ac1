// The margin on the built-in sample scan against the generator's ground-truth gingival margin.

#include <gtest/gtest.h>

#include <cstdio>

#include "geometry/core/mesh_info.h"
#include "geometry/cut/cut_along_polyline.h"
#include "geometry/margin/crown_fixture.h"
#include "geometry/margin/margin_tracer.h"
#include "geometry/margin/polyline_on_surface.h"
#include "geometry/margin/propose_margin.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

struct Sample {
    MolarAnatomy anatomy;
    TriMesh scan;
};

const Sample* sample() {
    static const Sample* s = []() -> const Sample* {
        auto a = make_molar(molar_params_from_seed(1));
        if (!a) return nullptr;
        auto scan = make_scan(*a, {});
        if (!scan) return nullptr;
        return new Sample{std::move(*a), std::move(*scan)};
    }();
    return s;
}

/// `n` points at equal arc length along the closed polyline.
std::vector<Eigen::Vector3d> at_arc_lengths(const std::vector<Eigen::Vector3d>& loop, int n) {
    return resample_closed(loop, closed_polyline_length(loop) / n);
}

TEST(MarginSample, EightPicksNearTheTrueMargin) {
    const Sample* s = sample();
    ASSERT_NE(s, nullptr) << "the sample generator failed";
    const auto& truth = s->anatomy.gingival_margin;
    ASSERT_GE(truth.size(), 10u);
    const TriangleBvh bvh(s->scan);
    std::vector<Eigen::Vector3d> picks = at_arc_lengths(truth, 8);
    for (auto& p : picks)
        p = bvh.closest_point(p + 0.15 * s->anatomy.axis_direction)
                ->point;  // 0.15 mm off, up the crown
    auto tracer = MarginTracer::create(s->scan);
    ASSERT_TRUE(tracer) << tracer.error().message;
    auto line = tracer->trace_closed(picks);
    ASSERT_TRUE(line) << line.error().message;
    auto [mean_a, max_a] = testing::polyline_deviation(line->points, truth);
    auto [mean_b, max_b] = testing::polyline_deviation(truth, line->points);
    std::printf(
        "[ sample seed 1, %zu scan triangles ] traced %zu points, %.2f mm (truth %.2f mm)\n"
        "  traced->true mean %.4f max %.4f mm; true->traced mean %.4f max %.4f mm\n",
        s->scan.n_faces(), line->points.size(), line->length_mm, closed_polyline_length(truth),
        mean_a, max_a, mean_b, max_b);
    EXPECT_LE(mean_a, 0.05);
    EXPECT_LE(mean_b, 0.05);

    // The cut along it gives a crown disc away from the scan's open base.
    auto cut = cut_along_polyline(s->scan, line->points);
    ASSERT_TRUE(cut) << cut.error().message;
    EXPECT_GT(cut->crown.n_faces(), 1000u);
    int boundary = 0;
    for (auto h : cut->crown.halfedges()) boundary += cut->crown.is_boundary(h);
    EXPECT_EQ(static_cast<std::size_t>(boundary), cut->cut_loop.size());
    // Cut quality: few boundary edges per mm of margin (no splinters) and almost no collinear faces
    // (sample: ~1040 edges over 31.8 mm, 6 of ~58k faces; with snap_fraction 0.05 it was 3900 /
    // 1100).
    const MeshInfo info = analyze_mesh(cut->crown);
    std::printf("[ cut ] %d boundary edges over %.2f mm, %zu of %zu faces degenerate\n", boundary,
                line->length_mm, info.degenerate_faces, info.faces);
    EXPECT_LT(boundary, static_cast<int>(60.0 * line->length_mm));
    EXPECT_LT(info.degenerate_faces, info.faces / 2000);
}

TEST(MarginSample, ProposalFromAHint) {
    const Sample* s = sample();
    ASSERT_NE(s, nullptr) << "the sample generator failed";
    const TriangleBvh bvh(s->scan);
    const Eigen::Vector3d top = s->anatomy.axis_origin + 20.0 * s->anatomy.axis_direction;
    auto hit = bvh.intersect(top, -s->anatomy.axis_direction);
    ASSERT_TRUE(hit);
    auto loop = propose_margin(s->scan, hit->point);
    ASSERT_TRUE(loop) << loop.error().message;
    auto [mean_a, max_a] = testing::polyline_deviation(*loop, s->anatomy.gingival_margin);
    auto [mean_b, max_b] = testing::polyline_deviation(s->anatomy.gingival_margin, *loop);
    std::printf(
        "[ sample proposal ] proposed->true mean %.4f max %.4f; true->proposed mean %.4f max %.4f "
        "mm\n",
        mean_a, max_a, mean_b, max_b);
    EXPECT_LT(mean_a, 0.05);
    EXPECT_LT(mean_b, 0.05);
}

TEST(MarginSample, ProposalHoldsOnOtherTeeth) {
    // Other seeds: other sizes, cusp heights, tilts and rotations, and other neighbour contacts.
    for (std::uint64_t seed : {2u, 3u, 4u}) {
        auto a = make_molar(molar_params_from_seed(seed));
        ASSERT_TRUE(a) << a.error().message;
        auto scan = make_scan(*a, {});
        ASSERT_TRUE(scan) << scan.error().message;
        const TriangleBvh bvh(*scan);
        auto hit = bvh.intersect(a->axis_origin + 20.0 * a->axis_direction, -a->axis_direction);
        ASSERT_TRUE(hit);
        auto loop = propose_margin(*scan, hit->point);
        ASSERT_TRUE(loop) << "seed " << seed << ": " << loop.error().message;
        auto [mean_a, max_a] = testing::polyline_deviation(*loop, a->gingival_margin);
        auto [mean_b, max_b] = testing::polyline_deviation(a->gingival_margin, *loop);
        std::printf(
            "[ proposal seed %u ] proposed->true mean %.4f max %.4f; true->proposed mean %.4f max "
            "%.4f mm\n",
            static_cast<unsigned>(seed), mean_a, max_a, mean_b, max_b);
        EXPECT_LT(mean_a, 0.05) << "seed " << seed;
        EXPECT_LT(mean_b, 0.05) << "seed " << seed;
    }
}

}  // namespace
}  // namespace crownprep::geo
