#include <gtest/gtest.h>

#include <fstream>

#include "app/case/case_file.h"
#include "fixtures/fixtures.h"

namespace app = crownprep::app;
namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using crownprep::fixtures::temp_dir;

namespace {

std::string minimal_case(const std::string& extra_parameters = "") {
    return R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "scan.stl"},
               "parameters": {)" + extra_parameters + "}}";
}

void touch(const fs::path& p) { std::ofstream(p) << "solid x\nendsolid x\n"; }

}  // namespace

TEST(CaseFile, RoundTripKeepsEveryField) {
    const fs::path dir = temp_dir("case_roundtrip");
    touch(dir / "scan.stl");
    fs::create_directories(dir / "cbct");
    app::Case c;
    c.name = "patient 7, tooth 36";
    c.inputs.scan = dir / "scan.stl";
    c.inputs.cbct = dir / "cbct";
    c.picks.registration_scan = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9.5}, {0.25, -1, 2}};
    c.picks.registration_ct = {{11, 2, 3}, {14, 5, 6}, {17, 8, 9.5}, {10.25, -1, 2}};
    c.picks.margin = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}};
    c.picks.axis_origin = Eigen::Vector3d(0.5, 0.5, 7.0);
    c.parameters.occlusal_reduction_mm = 1.0;
    c.parameters.shoulder_width_mm = 0.5;
    c.parameters.convergence_deg = 4.0;
    c.parameters.margin_type = app::MarginType::Chamfer;
    c.parameters.axis_layers = 12;
    c.outputs.dir = dir / "results";
    ASSERT_TRUE(app::save_case(c, dir / "case.json"));

    auto back = app::load_case(dir / "case.json");
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->name, c.name);
    EXPECT_EQ(back->inputs.scan, c.inputs.scan);
    EXPECT_EQ(back->inputs.cbct, c.inputs.cbct);
    ASSERT_EQ(back->picks.registration_scan.size(), 4u);
    EXPECT_TRUE(back->picks.registration_scan[3].isApprox(c.picks.registration_scan[3]));
    EXPECT_TRUE(back->picks.registration_ct[2].isApprox(c.picks.registration_ct[2]));
    EXPECT_EQ(back->picks.margin.size(), 3u);
    ASSERT_TRUE(back->picks.axis_origin.has_value());
    EXPECT_DOUBLE_EQ(back->picks.axis_origin->z(), 7.0);
    EXPECT_DOUBLE_EQ(back->parameters.occlusal_reduction_mm, 1.0);
    EXPECT_DOUBLE_EQ(back->parameters.shoulder_width_mm, 0.5);
    EXPECT_DOUBLE_EQ(back->parameters.convergence_deg, 4.0);
    EXPECT_EQ(back->parameters.margin_type, app::MarginType::Chamfer);
    EXPECT_EQ(back->parameters.axis_layers, 12);
    EXPECT_EQ(back->outputs.dir, dir / "results");

    // Paths below the case folder are stored relative, so a case folder can be moved.
    std::ifstream in(dir / "case.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("\"scan\": \"scan.stl\""), std::string::npos) << text;
}

TEST(CaseFile, DefaultsAreThePapersFirstStandard) {
    auto c = app::parse_case(minimal_case(), "/tmp");
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_DOUBLE_EQ(c->parameters.occlusal_reduction_mm, 2.0);
    EXPECT_DOUBLE_EQ(c->parameters.shoulder_width_mm, 1.0);
    EXPECT_DOUBLE_EQ(c->parameters.convergence_deg, 6.0);
    EXPECT_EQ(c->inputs.scan, fs::path("/tmp/scan.stl"));
}

struct BadCase {
    const char* json;
    geo::ErrorCode code;
    const char* must_mention;
};

class CaseFileErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(CaseFileErrors, NameTheField) {
    auto c = app::parse_case(GetParam().json, "/tmp");
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, GetParam().code);
    EXPECT_NE(c.error().message.find(GetParam().must_mention), std::string::npos) << c.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    All, CaseFileErrors,
    ::testing::Values(
        BadCase{"{not json", geo::ErrorCode::InvalidInput, "not valid JSON"},
        BadCase{"[1,2]", geo::ErrorCode::InvalidInput, "JSON object"},
        BadCase{R"({"version": 1, "inputs": {"scan": "a.stl"}})", geo::ErrorCode::InvalidInput, "format"},
        BadCase{R"({"format": "crownprep-case", "version": 99, "inputs": {"scan": "a.stl"}})",
                geo::ErrorCode::Unsupported, "newer"},
        BadCase{R"({"format": "crownprep-case", "version": "1", "inputs": {"scan": "a.stl"}})",
                geo::ErrorCode::InvalidInput, "version"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {}})",
                geo::ErrorCode::InvalidInput, "inputs.scan"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": 5}})",
                geo::ErrorCode::InvalidInput, "inputs.scan"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "parameters": {"shoulder_width_mm": 7}})",
                geo::ErrorCode::InvalidInput, "parameters.shoulder_width_mm"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "parameters": {"convergence_deg": "six"}})",
                geo::ErrorCode::InvalidInput, "parameters.convergence_deg"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "parameters": {"margin_type": "knife"}})",
                geo::ErrorCode::InvalidInput, "parameters.margin_type"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "parameters": {"axis_layers": 1}})",
                geo::ErrorCode::InvalidInput, "parameters.axis_layers"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "picks": {"registration": {"scan": [[0,0,0]], "ct": []}}})",
                geo::ErrorCode::InvalidInput, "pairs"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "picks": {"margin": [[0,0]]}})",
                geo::ErrorCode::InvalidInput, "picks.margin[0]"},
        BadCase{R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "a.stl"},
                    "picks": {"axis_origin": [0, 1e300, 0]}})",
                geo::ErrorCode::InvalidInput, "picks.axis_origin"}));

TEST(CaseFile, MissingInputFileIsNamed) {
    const fs::path dir = temp_dir("case_missing");
    std::ofstream(dir / "case.json") << minimal_case();
    auto c = app::load_case(dir / "case.json");
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, geo::ErrorCode::Io);
    EXPECT_NE(c.error().message.find("inputs.scan"), std::string::npos) << c.error().message;
}

TEST(CaseFile, MissingCaseFileIsAnIoError) {
    auto c = app::load_case("/nonexistent/case.json");
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, geo::ErrorCode::Io);
}

TEST(CaseFile, SaveIntoMissingFolderFailsAndWritesNothing) {
    app::Case c;
    c.inputs.scan = "/tmp/scan.stl";
    auto r = app::save_case(c, "/nonexistent_dir_for_test/case.json");
    EXPECT_FALSE(r);
    EXPECT_FALSE(fs::exists("/nonexistent_dir_for_test"));
}
