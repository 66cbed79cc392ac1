// End to end: the built-in sample case as `crownprep sample` writes it, read back from disk and
// checked against its own ground truth.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "app/case/case_file.h"
#include "app/case/sample_case.h"
#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"
#include "geometry/spatial/bvh.h"
#include "geometry/volume/dicom_series.h"

namespace app = crownprep::app;
namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using crownprep::fixtures::read_bytes;

namespace {

Eigen::Vector3d vec(const nlohmann::json& j) {
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

Eigen::Matrix4d mat(const nlohmann::json& j) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
    return m;
}

// One generated case shared by the tests of this file (generation takes seconds).
class SampleCase : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new fs::path(crownprep::fixtures::temp_dir("sample_seed1") / "case");
        auto r = app::generate_sample_case(*dir_, 1, false);
        ASSERT_TRUE(r) << r.error().message;
        std::ifstream in(*dir_ / "truth.json");
        truth_ = new nlohmann::json(nlohmann::json::parse(in));
    }
    static void TearDownTestSuite() {
        fs::remove_all(dir_->parent_path());
        delete dir_;
        delete truth_;
    }
    static fs::path* dir_;
    static nlohmann::json* truth_;
};
fs::path* SampleCase::dir_ = nullptr;
nlohmann::json* SampleCase::truth_ = nullptr;

}  // namespace

TEST_F(SampleCase, WritesEveryFileAndAValidCase) {
    for (const char* name : {"tooth_truth.stl", "scan.stl", "cbct", "truth.json", "case.json"})
        EXPECT_TRUE(fs::exists(*dir_ / name)) << name;
    EXPECT_FALSE(fs::exists(dir_->string() + ".partial"));
    auto c = app::load_case(*dir_ / "case.json");
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->inputs.scan, *dir_ / "scan.stl");
    EXPECT_EQ(c->picks.registration_scan.size(), 4u);
    EXPECT_GE(c->picks.margin.size(), 6u);
}

TEST_F(SampleCase, ACachedSampleFromAnOlderGeneratorIsNotReused) {
    EXPECT_TRUE(app::is_current_sample(*dir_));
    EXPECT_EQ((*truth_)["generator"].get<int>(), app::kSampleGeneratorVersion);
    // A copy whose truth.json says an older generator wrote it (or that is missing) is stale.
    const fs::path stale = dir_->parent_path() / "stale";
    fs::create_directories(stale);
    fs::copy_file(*dir_ / "case.json", stale / "case.json", fs::copy_options::overwrite_existing);
    EXPECT_FALSE(app::is_current_sample(stale)) << "no truth.json";
    nlohmann::json old = *truth_;
    old["generator"] = app::kSampleGeneratorVersion - 1;
    std::ofstream(stale / "truth.json") << old.dump();
    EXPECT_FALSE(app::is_current_sample(stale));
    std::ofstream(stale / "truth.json") << "{ not json";
    EXPECT_FALSE(app::is_current_sample(stale));
}

TEST_F(SampleCase, ToothIsAClosedMolarOfNaturalSize) {
    auto tooth = geo::read_mesh(*dir_ / "tooth_truth.stl");
    ASSERT_TRUE(tooth) << tooth.error().message;
    const geo::MeshInfo info = geo::analyze_mesh(*tooth);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    EXPECT_EQ(info.nonmanifold_edges, 0u);
    ASSERT_TRUE(info.volume_mm3.has_value());
    EXPECT_GT(*info.volume_mm3, 500.0);
    EXPECT_LT(*info.volume_mm3, 1600.0);
    // Crown ~11 x 10 mm; whole tooth (crown 7.5 + roots 13-14) ~ 20-23 mm along the axis.
    const auto& morph = (*truth_)["morphology"];
    EXPECT_NEAR(morph["mesiodistal_mm"].get<double>(), 11.0, 1.0);
    const double along_axis = info.box.size().z();
    EXPECT_GT(along_axis, 17.0);
    EXPECT_LT(along_axis, 25.0);
}

TEST_F(SampleCase, ScanIsAnOpenFineMeshAroundTheCrown) {
    auto scan = geo::read_mesh(*dir_ / "scan.stl");
    ASSERT_TRUE(scan) << scan.error().message;
    const geo::MeshInfo info = geo::analyze_mesh(*scan);
    EXPECT_GE(info.faces, 100000u);
    EXPECT_FALSE(info.closed);
    EXPECT_GE(info.boundary_loops, 1u);
    EXPECT_EQ(info.components, 1u);
    EXPECT_GT(info.mean_edge_mm, 0.05);
    EXPECT_LT(info.mean_edge_mm, 0.2);
}

TEST_F(SampleCase, GroundTruthIsConsistentWithTheMeshes) {
    auto tooth = geo::read_mesh(*dir_ / "tooth_truth.stl");
    auto scan = geo::read_mesh(*dir_ / "scan.stl");
    ASSERT_TRUE(tooth && scan);
    const geo::TriangleBvh tooth_bvh(*tooth), scan_bvh(*scan);

    const Eigen::Matrix4d m = mat((*truth_)["ct_to_scan"]);
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    EXPECT_TRUE((R.transpose() * R).isIdentity(1e-9));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
    EXPECT_TRUE(m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));
    Eigen::Isometry3d ct_to_scan(m);

    // Landmarks: on the tooth surface, and the CT copies are the same points mapped by the truth.
    const auto& lm = (*truth_)["landmarks"];
    ASSERT_EQ(lm["scan"].size(), 4u);
    for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d s = vec(lm["scan"][i]), c = vec(lm["ct"][i]);
        EXPECT_LT((ct_to_scan * c - s).norm(), 1e-9);
        EXPECT_LT(tooth_bvh.closest_point(s)->distance, 0.02) << "landmark " << i;
    }
    // The four landmarks are not coplanar (registration needs it).
    Eigen::Matrix3d span;
    for (int i = 0; i < 3; ++i) span.col(i) = vec(lm["scan"][i + 1]) - vec(lm["scan"][0]);
    EXPECT_GT(std::abs(span.determinant()), 1.0);

    // The margin is a closed loop on the tooth, and the scan surface passes through it.
    const auto& margin = (*truth_)["margin"];
    ASSERT_GE(margin.size(), 50u);
    double max_tooth = 0, max_scan = 0;
    for (const auto& p : margin) {
        max_tooth = std::max(max_tooth, tooth_bvh.closest_point(vec(p))->distance);
        max_scan = std::max(max_scan, scan_bvh.closest_point(vec(p))->distance);
    }
    EXPECT_LT(max_tooth, 0.02);
    EXPECT_LT(max_scan, 0.08);

    // The axis points occlusally: the cusp tips lie on its positive side.
    const Eigen::Vector3d origin = vec((*truth_)["axis"]["origin"]);
    const Eigen::Vector3d dir = vec((*truth_)["axis"]["direction"]);
    EXPECT_NEAR(dir.norm(), 1.0, 1e-9);
    for (const auto& p : lm["scan"]) EXPECT_GT((vec(p) - origin).dot(dir), 3.0);
}

TEST_F(SampleCase, CbctReadsBackAndShowsTheToothWhereTheTruthSaysItIs) {
    geo::Report report;
    auto volume = geo::read_dicom_series(*dir_ / "cbct", &report);
    ASSERT_TRUE(volume) << volume.error().message;
    const double voxel = (*truth_)["voxel_mm"].get<double>();
    EXPECT_GE(voxel, 0.2);
    EXPECT_LE(voxel, 0.3);
    EXPECT_NEAR(volume->spacing_mm.x(), voxel, 1e-6);
    EXPECT_NEAR(volume->spacing_mm.z(), voxel, 1e-6);
    EXPECT_GT(volume->dims[2], 40);

    auto tooth = geo::read_mesh(*dir_ / "tooth_truth.stl");
    ASSERT_TRUE(tooth);
    const Eigen::Isometry3d scan_to_ct = Eigen::Isometry3d(mat((*truth_)["ct_to_scan"])).inverse();
    // Just inside the surface the CBCT is tooth-bright, just outside it is not.
    int checked = 0, agree = 0;
    for (auto v : tooth->vertices()) {
        if (v.idx() % 97 != 0) continue;
        const Eigen::Vector3d p = geo::to_eigen(tooth->point(v));
        const Eigen::Vector3d n = geo::to_eigen(tooth->normal(v)).normalized();
        const double inside = volume->sample_hu(scan_to_ct * (p - 0.6 * n));
        const double outside = volume->sample_hu(scan_to_ct * (p + 0.6 * n));
        ++checked;
        if (inside > 1200 && inside - outside > 400) ++agree;
    }
    ASSERT_GT(checked, 100);
    EXPECT_GT(double(agree) / checked, 0.95) << agree << " of " << checked;
    // Cusp tips are enamel.
    for (const auto& p : (*truth_)["landmarks"]["ct"]) {
        const Eigen::Vector3d tip = vec(p);
        const Eigen::Vector3d towards_centre = (scan_to_ct * Eigen::Vector3d(vec((*truth_)["axis"]["origin"])) - tip).normalized();
        EXPECT_GT(volume->sample_hu(tip + 0.5 * towards_centre), 2000.0);
    }
}

TEST(SampleCaseDeterminism, SameSeedSameFilesOtherSeedOtherTooth) {
    const fs::path root = crownprep::fixtures::temp_dir("sample_det");
    ASSERT_TRUE(app::generate_sample_case(root / "a", 3, false));
    ASSERT_TRUE(app::generate_sample_case(root / "b", 3, false));
    ASSERT_TRUE(app::generate_sample_case(root / "c", 4, false));
    EXPECT_EQ(read_bytes(root / "a" / "tooth_truth.stl"), read_bytes(root / "b" / "tooth_truth.stl"));
    EXPECT_EQ(read_bytes(root / "a" / "scan.stl"), read_bytes(root / "b" / "scan.stl"));
    EXPECT_EQ(read_bytes(root / "a" / "truth.json"), read_bytes(root / "b" / "truth.json"));
    EXPECT_NE(read_bytes(root / "a" / "tooth_truth.stl"), read_bytes(root / "c" / "tooth_truth.stl"));
    fs::remove_all(root);
}
