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
    using app::CtPoint;
    using app::ScanPoint;
    using V = Eigen::Vector3d;
    c.picks.registration_scan = {ScanPoint{V(1, 2, 3)}, ScanPoint{V(4, 5, 6)}, ScanPoint{V(7, 8, 9.5)},
                                 ScanPoint{V(0.25, -1, 2)}};
    c.picks.registration_ct = {CtPoint{V(11, 2, 3)}, CtPoint{V(14, 5, 6)}, CtPoint{V(17, 8, 9.5)},
                               CtPoint{V(10.25, -1, 2)}};
    c.picks.margin = {ScanPoint{V(0, 0, 1)}, ScanPoint{V(1, 0, 1)}, ScanPoint{V(1, 1, 1)}};
    c.picks.axis_origin = ScanPoint{V(0.5, 0.5, 7.0)};
    c.picks.segmentation_seed = CtPoint{V(-3, 4, 70)};
    c.orientation.occlusal = V(0, 1, 0);
    ASSERT_TRUE(c.parameters.set(app::ParamId::OcclusalReductionMm, 1.0));
    ASSERT_TRUE(c.parameters.set(app::ParamId::ShoulderWidthMm, 0.5));
    ASSERT_TRUE(c.parameters.set(app::ParamId::ConvergenceDeg, 4.0));
    ASSERT_TRUE(c.parameters.set(app::ParamId::MarginType, "chamfer"));
    ASSERT_TRUE(c.parameters.set(app::ParamId::AxisLayers, 12));
    ASSERT_TRUE(c.parameters.set(app::ParamId::LaserSpotUm, 30));
    c.view.has_camera = true;
    c.view.target = {1, 2, 3};
    c.view.distance_mm = 42;
    c.view.orientation = {0, 1, 0, 0};
    c.view.tool = "margin";
    c.view.visible = {{"scan", false}, {"fused tooth", true}};
    c.outputs.dir = dir / "results";
    ASSERT_TRUE(app::save_case(c, dir / "case.json"));

    auto back = app::load_case(dir / "case.json");
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->name, c.name);
    EXPECT_EQ(back->inputs.scan, c.inputs.scan);
    EXPECT_EQ(back->inputs.cbct, c.inputs.cbct);
    ASSERT_EQ(back->picks.registration_scan.size(), 4u);
    EXPECT_TRUE(back->picks.registration_scan[3].mm.isApprox(c.picks.registration_scan[3].mm));
    EXPECT_TRUE(back->picks.registration_ct[2].mm.isApprox(c.picks.registration_ct[2].mm));
    EXPECT_EQ(back->picks.margin.size(), 3u);
    ASSERT_TRUE(back->picks.axis_origin.has_value());
    EXPECT_DOUBLE_EQ(back->picks.axis_origin->mm.z(), 7.0);
    EXPECT_EQ(back->parameters, c.parameters);
    EXPECT_EQ(back->parameters.margin_type(), app::MarginType::Chamfer);
    EXPECT_EQ(back->outputs.dir, dir / "results");
    // The whole document comes back, not only the fields checked above.
    EXPECT_TRUE(back->same_document(c));

    // Paths below the case folder are stored relative, so a case folder can be moved.
    std::ifstream in(dir / "case.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("\"scan\": \"scan.stl\""), std::string::npos) << text;
}

TEST(CaseFile, DefaultsAreThePapersFirstStandard) {
    auto c = app::parse_case(minimal_case(), "/tmp");
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_DOUBLE_EQ(c->parameters.get(app::ParamId::OcclusalReductionMm), 2.0);
    EXPECT_DOUBLE_EQ(c->parameters.get(app::ParamId::ShoulderWidthMm), 1.0);
    EXPECT_DOUBLE_EQ(c->parameters.get(app::ParamId::ConvergenceDeg), 6.0);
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
                    "parameters": {"axis_layers": 12.5}})",
                geo::ErrorCode::InvalidInput, "whole number"},
        BadCase{R"({"format": "crownprep-case", "version": 2, "inputs": {"scan": "a.stl"},
                    "parameters": {"shoulder_widht_mm": 1}})",
                geo::ErrorCode::InvalidInput, "parameters.shoulder_widht_mm: unknown parameter"},
        BadCase{R"({"format": "crownprep-case", "version": 2, "inputs": {"scan": "a.stl"},
                    "orientation": {"occlusal": [0, 0, 0]}})",
                geo::ErrorCode::InvalidInput, "orientation.occlusal"},
        BadCase{R"({"format": "crownprep-case", "version": 2, "inputs": {"scan": "a.stl"},
                    "view": {"camera": {"target": [0, 0, 0], "orientation": [0, 0, 0, 0]}}})",
                geo::ErrorCode::InvalidInput, "view.camera.orientation"},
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

TEST(ParameterTable, OneRowPerParameterWithConsistentRanges) {
    const auto table = app::parameter_table();
    ASSERT_EQ(table.size(), app::kParamCount);
    for (std::size_t i = 0; i < table.size(); ++i) {
        const app::ParameterSpec& s = table[i];
        EXPECT_EQ(static_cast<std::size_t>(s.id), i) << s.key;
        EXPECT_LT(s.min, s.max) << s.key;
        EXPECT_TRUE(app::check_value(s, s.default_value)) << s.key << ": default outside its range";
        EXPECT_GT(s.step, 0) << s.key;
        EXPECT_NE(std::string(s.help), "") << s.key;
        EXPECT_EQ(app::find_parameter(s.key), &s);
        if (s.kind == app::ParamKind::Choice) {
            EXPECT_EQ(s.choices.size(), static_cast<std::size_t>(s.max) + 1) << s.key;
        }
    }
}

TEST(ParameterTable, TheIssuesDesignRanges) {
    // The ranges the design issue gives: occlusal 0.5-3 mm, shoulder 0.3-1.5 mm, convergence 2-20 deg.
    EXPECT_EQ(app::spec(app::ParamId::OcclusalReductionMm).min, 0.5);
    EXPECT_EQ(app::spec(app::ParamId::OcclusalReductionMm).max, 3.0);
    EXPECT_EQ(app::spec(app::ParamId::ShoulderWidthMm).min, 0.3);
    EXPECT_EQ(app::spec(app::ParamId::ShoulderWidthMm).max, 1.5);
    EXPECT_EQ(app::spec(app::ParamId::ConvergenceDeg).min, 2.0);
    EXPECT_EQ(app::spec(app::ParamId::ConvergenceDeg).max, 20.0);
}

TEST(ParameterTable, CaseFileRefusesWhatTheTableRefuses) {
    // The case file reads through the table: a value just outside a range is refused with it.
    for (const app::ParameterSpec& s : app::parameter_table()) {
        if (s.kind == app::ParamKind::Choice) continue;
        const std::string above = std::to_string(s.max + (s.kind == app::ParamKind::Integer ? 1.0 : 1e-3 * (s.max - s.min)));
        auto c = app::parse_case(minimal_case("\"" + std::string(s.key) + "\": " + above), "/tmp");
        ASSERT_FALSE(c) << s.key << " accepted " << above;
        EXPECT_NE(c.error().message.find(s.key), std::string::npos) << c.error().message;
        auto ok = app::parse_case(minimal_case("\"" + std::string(s.key) + "\": " + std::to_string(s.max)), "/tmp");
        EXPECT_TRUE(ok) << s.key << ": " << (ok ? "" : ok.error().message);
    }
}

TEST(ParameterTable, PresetsFromTheAssetsFillTheirKeys) {
    // Design presets from the designer; laser presets from assets/presets/laser.json (embedded at
    // build time: every entry must read, a typo would drop it).
    EXPECT_EQ(app::presets(app::PresetKind::Design).size(), 6u);
    EXPECT_EQ(app::presets(app::PresetKind::Laser).size(), 3u);
    const app::ParameterPreset* finish =
        app::find_preset(app::PresetKind::Laser, "scan_and_finish");
    ASSERT_NE(finish, nullptr);
    EXPECT_EQ(finish->get(app::ParamId::LaserFinishRounds), 3.0);
    const app::ParameterPreset* p = app::find_preset(app::PresetKind::Design, "paper-b");
    ASSERT_NE(p, nullptr);
    app::ParameterValues v;
    ASSERT_TRUE(app::apply_preset(*p, v));
    EXPECT_DOUBLE_EQ(v.get(app::ParamId::OcclusalReductionMm), 1.0);
    EXPECT_DOUBLE_EQ(v.get(app::ParamId::ShoulderWidthMm), 0.5);
    EXPECT_DOUBLE_EQ(v.get(app::ParamId::ConvergenceDeg), 4.0);
    for (const auto& preset : app::presets(app::PresetKind::Design)) {
        for (app::ParamId id : {app::ParamId::OcclusalReductionMm, app::ParamId::ShoulderWidthMm,
                                app::ParamId::ConvergenceDeg, app::ParamId::MarginType})
            EXPECT_TRUE(preset.get(id).has_value()) << preset.key << " lacks " << app::spec(id).key;
        EXPECT_FALSE(preset.source.empty()) << preset.key;
    }
    // The table's laser defaults are the published system's preset.
    const app::ParameterPreset* published = app::find_preset(app::PresetKind::Laser, "published");
    ASSERT_NE(published, nullptr);
    for (const auto& [id, value] : published->values)
        EXPECT_DOUBLE_EQ(app::spec(id).default_value, value) << app::spec(id).key;
}

TEST(CaseFile, VersionOneFilesStillRead) {
    auto c = app::parse_case(R"({"format": "crownprep-case", "version": 1, "inputs": {"scan": "s.stl"},
        "picks": {"registration": {"scan": [[1,2,3]], "ct": [[4,5,6]]}, "margin": [], "axis_origin": null,
                  "segmentation_seed": [1, 2, 3]},
        "parameters": {"occlusal_reduction_mm": 2.0, "shoulder_width_mm": 1.0, "convergence_deg": 6.0,
                       "margin_type": "shoulder", "line_angle_radius_mm": 0.3, "margin_height_mm": 0.0,
                       "iso_hu": 1000, "axis_layers": 10}, "outputs": {"dir": "out"}})", "/tmp");
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->picks.registration_ct[0].mm, Eigen::Vector3d(4, 5, 6));
    EXPECT_EQ(c->picks.segmentation_seed->mm, Eigen::Vector3d(1, 2, 3));
}
