#include "geometry/evaluate/metrics_json.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/evaluate/analytic_prep_fixture.h"
#include "geometry/evaluate/preparation_evaluator.h"

namespace crownprep::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(MetricsJson, HoldsTheIssuesKeysWithErrorsAgainstTheDesign) {
    fixtures::AnalyticPrepParams p;
    p.columns = 128;
    p.row_spacing_mm = 0.15;
    p.convergence_rad = 5.0 * kDeg;
    const auto prep = fixtures::make_analytic_prep(p);
    EvaluateOptions o;
    o.design = DesignValues{2.0, 1.0, 6.0 * kDeg};
    auto e = evaluate_preparation(prep.original, prep.prepared, o);
    ASSERT_TRUE(e) << e.error().message;
    const auto j = nlohmann::json::parse(metrics_json(*e));
    for (const char* key : {"occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg"}) {
        ASSERT_TRUE(j.contains(key)) << key;
        const auto& k = j[key];
        for (const char* s : {"values", "mean", "sd", "min", "max", "design", "error"})
            EXPECT_TRUE(k.contains(s)) << key << "." << s;
        for (const char* s : {"mean", "sd", "min", "max"})
            EXPECT_TRUE(k["error"][s].is_number()) << key << ".error." << s;
    }
    EXPECT_EQ(j["shoulder_width_mm"]["values"].size(), 6u);
    EXPECT_EQ(j["convergence_deg"]["values"].size(), 3u);
    EXPECT_EQ(j["occlusal_reduction_mm"]["values"].size(), e->occlusal_reduction.values.size());
    EXPECT_NEAR(j["convergence_deg"]["mean"].get<double>(), 5.0, 0.01);  // degrees in the file
    EXPECT_NEAR(j["convergence_deg"]["design"].get<double>(), 6.0, 1e-12);
    EXPECT_NEAR(j["convergence_deg"]["error"]["mean"].get<double>(), 1.0, 0.01);
    EXPECT_NEAR(j["shoulder_width_mm"]["mean"].get<double>(), e->shoulder_width.summary.mean,
                1e-12);
    EXPECT_EQ(j["paper_section_angles_deg"], nlohmann::json::parse("[0, 180, 60, 240, 120, 300]"));
    EXPECT_EQ(j["circumference"]["angles_deg"].size(), 36u);
    EXPECT_EQ(j["circumference"]["convergence_deg"]["values"].size(), 18u);
    EXPECT_EQ(j["sections"].size(), 72u);
    EXPECT_EQ(j["axis"]["source"], "inner_margin");
    EXPECT_EQ(j["margin"]["outer_loops"], 1);
    EXPECT_TRUE(j["margin"]["inner_closed"].get<bool>());
    EXPECT_GT(j["volume"]["removed_mm3"].get<double>(), 0.0);
    EXPECT_FALSE(j.contains("pulp"));
    EXPECT_TRUE(j["warnings"].is_array());
    // Without a design there is no error block; an empty statistic is null, not NaN text.
    Evaluation bare = *e;
    bare.shoulder_width = ParameterStats{};
    const auto k = nlohmann::json::parse(metrics_json(bare, -1));
    EXPECT_TRUE(k["shoulder_width_mm"]["mean"].is_null());
    EXPECT_FALSE(k["shoulder_width_mm"].contains("error"));
}

TEST(DesignJson, ParsesTheThreeKeys) {
    Report report;
    auto d = parse_design_json(
        R"({"occlusal_reduction_mm": 2, "shoulder_width_mm": 1.0, "convergence_deg": 6,
                                   "margin_type": "shoulder"})",
        &report);
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_EQ(*d->occlusal_reduction_mm, 2.0);
    EXPECT_EQ(*d->shoulder_width_mm, 1.0);
    EXPECT_NEAR(*d->convergence_rad, 6.0 * kDeg, 1e-15);
    ASSERT_EQ(report.warnings.size(), 1u);  // the unknown key is reported, not fatal
    EXPECT_NE(report.warnings[0].find("margin_type"), std::string::npos);
    auto partial = parse_design_json(R"({"convergence_deg": 4})");
    ASSERT_TRUE(partial);
    EXPECT_FALSE(partial->shoulder_width_mm);
    // Round trip.
    auto again = parse_design_json(design_json(*d));
    ASSERT_TRUE(again);
    EXPECT_NEAR(*again->convergence_rad, *d->convergence_rad, 1e-15);
}

TEST(DesignJson, BadDesignFilesAreClearErrors) {
    auto expect_error = [](std::string_view text, const char* needle) {
        auto d = parse_design_json(text, nullptr, "case/DESIGN.json");
        ASSERT_FALSE(d) << text;
        EXPECT_EQ(d.error().code, ErrorCode::InvalidInput);
        EXPECT_NE(d.error().message.find(needle), std::string::npos) << d.error().message;
        EXPECT_NE(d.error().message.find("case/DESIGN.json"), std::string::npos)
            << d.error().message;
    };
    expect_error(R"({"occlusal_reduction_mm": 2,)", "not valid JSON (at byte");
    expect_error("", "not valid JSON");
    expect_error("[2, 1, 6]", "expected an object");
    expect_error(R"({"shoulder_width_mm": "1.0"})", "must be a number");
    expect_error(R"({"shoulder_width_mm": -0.5})", "outside [0, 10] mm");
    expect_error(R"({"convergence_deg": 95})", "outside (-90, 90) degrees");
    expect_error(R"({"convergence_deg": null})", "must be a number");
    expect_error(R"({})", "none of");
    expect_error(R"({"occlusal_reduction": 2})", "none of");
    auto missing = read_design_json(fixtures::temp_dir("design") / "nope.json");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, ErrorCode::Io);
    const auto path = fixtures::temp_dir("design") / "DESIGN.json";
    std::ofstream(path)
        << R"({"occlusal_reduction_mm": 1, "shoulder_width_mm": 0.5, "convergence_deg": 4})";
    auto ok = read_design_json(path);
    ASSERT_TRUE(ok) << ok.error().message;
    EXPECT_EQ(*ok->shoulder_width_mm, 0.5);
}

}  // namespace
}  // namespace crownprep::geo
