// Regression tests for what fuzzing the case file and the CLI's JSON inputs found
// (fuzz/case_fuzz.cpp, fuzz/cli_json_fuzz.cpp): a clear InvalidInput, never an exception.

#include <gtest/gtest.h>

#include <fstream>

#include "app/case/case_file.h"
#include "app/case/stages/stage_common.h"
#include "fixtures/fixtures.h"

namespace crownprep::app {
namespace {

// Found by fuzz_case: a number too large for a double made json::parse throw out_of_range.406,
// which parse_case did not catch (only parse_error): `crownprep run` said "internal error".
TEST(JsonInputsFuzzRegression, CaseWithANumberTooLargeForADoubleIsInvalidInput) {
    const std::string text =
        R"({"format": "crownprep-case", "version": 99999999999999991e308, "inputs": {"scan": "s.stl"}})";
    geo::Result<Case> c = geo::make_error(geo::ErrorCode::Internal, "not run");
    EXPECT_NO_THROW(c = parse_case(text, fixtures::temp_dir("fuzz_case")));
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(c.error().message.find("not valid JSON"), std::string::npos) << c.error().message;
}

// `crownprep fuse --transform T.json` where T.json is a list: json::value() threw type_error.306.
TEST(JsonInputsFuzzRegression, TransformFileThatIsNotAnObjectIsInvalidInput) {
    const auto dir = fixtures::temp_dir("fuzz_transform");
    for (const char* text : {"[1, 2, 3]", "\"matrix\"", "3", "null"}) {
        std::ofstream(dir / "t.json") << text;
        geo::Result<Eigen::Isometry3d> t = geo::make_error(geo::ErrorCode::Internal, "not run");
        EXPECT_NO_THROW(t = stages::read_transform_file(dir / "t.json")) << text;
        ASSERT_FALSE(t) << text;
        EXPECT_EQ(t.error().code, geo::ErrorCode::InvalidInput) << text;
        EXPECT_NE(t.error().message.find("not a JSON object"), std::string::npos)
            << t.error().message;
    }
    std::ofstream(dir / "t.json") << R"({"matrix": [[0,-1,0,1],[1,0,0,2],[0,0,1,3],[0,0,0,1]]})";
    auto t = stages::read_transform_file(dir / "t.json");
    ASSERT_TRUE(t) << t.error().message;
    EXPECT_NEAR(t->translation().y(), 2.0, 1e-12);
    EXPECT_NEAR((*t * Eigen::Vector3d(1, 0, 0)).y(), 1.0 + 2.0, 1e-12);
}

}  // namespace
}  // namespace crownprep::app
