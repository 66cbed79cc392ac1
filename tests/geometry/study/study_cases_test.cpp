#include "geometry/study/study_cases.h"

#include <gtest/gtest.h>

#include <any>
#include <cmath>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"

namespace crownprep::geo {
namespace {

TEST(StudyCases, SampleMolarCaseLoadsTheAnatomy) {
    const auto cases = sample_molar_cases(2, 3);
    ASSERT_EQ(cases.size(), 2u);
    EXPECT_EQ(cases[0].name, "sample-3");
    EXPECT_EQ(cases[1].name, "sample-4");
    auto d = cases[0].load({});
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_TRUE(analyze_mesh(d->original).closed);
    ASSERT_TRUE(d->pulp && d->axis);
    const auto& m = std::any_cast<const SampleCaseInput&>(d->designer_input);
    ASSERT_TRUE(m);
    EXPECT_EQ(m->params.seed, 3u);
    EXPECT_GT(m->gingival_margin.size(), 50u);
    EXPECT_NEAR(d->axis->direction.norm(), 1.0, 1e-12);
}

TEST(StudyCases, RealCrownMarginOnAnAnalyticCrown) {
    // A closed cylinder-like "crown" along +y: the cut 1.5 mm above its bottom is a circle.
    MeshArrays a = to_arrays(fixtures::icosphere(4, 5.0));
    for (auto& p : a.positions) p = Eigen::Vector3d(p.x(), 1.4 * p.y() + 20.0, p.z());
    const TriMesh crown = *build_trimesh(a);
    auto in = real_crown_margin(crown);
    ASSERT_TRUE(in) << in.error().message;
    EXPECT_GT(in->margin.size(), 100u);
    for (const auto& p : in->margin) EXPECT_NEAR(p.y(), 20.0 - 7.0 + 1.5, 1e-9);
    EXPECT_NEAR(in->axis.origin.y(), 20.0 - 7.0 + 1.5, 1e-9);
    EXPECT_NEAR(in->axis.origin.x(), 0.0, 0.05);
    EXPECT_EQ(in->axis.direction, Eigen::Vector3d::UnitY());
    // Evenly spaced by arc length (chords of a ~0.15 mm step on a circle of radius ~4.3 mm).
    for (std::size_t i = 0; i < in->margin.size(); ++i) {
        const double step = (in->margin[(i + 1) % in->margin.size()] - in->margin[i]).norm();
        EXPECT_LT(step, 0.16);
        EXPECT_GT(step, 0.13);
    }
    // Bad input.
    TriMesh open = crown;
    open.delete_face(*open.faces_begin(), false);
    open.garbage_collection();
    EXPECT_EQ(real_crown_margin(open).error().code, ErrorCode::InvalidInput);
    RealCrownOptions too_high;
    too_high.margin_height_mm = 50.0;
    EXPECT_EQ(real_crown_margin(crown, too_high).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(real_crown_margin(TriMesh{}).error().code, ErrorCode::InvalidInput);
}

TEST(StudyCases, RealCrownsFromTheSharedData) {
    const auto dir = fixtures::shared_data("sjtu_teethrecon/per_tooth");
    if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << dir << " is absent";
    auto files = premolar_and_molar_crowns(dir);
    ASSERT_TRUE(files) << files.error().message;
    EXPECT_EQ(files->size(), 16u);  // FDI 34-37 and 44-47 of two patients
    const auto cases = real_crown_cases(*files);
    auto d = cases[2].load({});
    ASSERT_TRUE(d) << d.error().message;
    const auto& in = std::any_cast<const RealCrownInput&>(d->designer_input);
    EXPECT_GT(in.margin.size(), 100u);
    EXPECT_EQ(premolar_and_molar_crowns(dir / "nope").error().code, ErrorCode::Io);
    EXPECT_EQ(premolar_and_molar_crowns(fixtures::temp_dir("empty_crowns")).error().code,
              ErrorCode::NotFound);
}

}  // namespace
}  // namespace crownprep::geo
