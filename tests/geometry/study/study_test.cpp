// The study runner, its statistics and its files, on analytic cases designed with known
// deviations (analytic_study_fixture.h).
#include "geometry/study/study.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "fixtures/fixtures.h"
#include "geometry/study/analytic_study_fixture.h"
#include "geometry/study/study_report.h"

namespace crownprep::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string read_text(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// PNG signature and IHDR size.
bool png_size(const std::filesystem::path& p, int& w, int& h) {
    const std::string s = read_text(p);
    if (s.size() < 24 || s.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return false;
    auto be32 = [&](std::size_t o) {
        return (static_cast<unsigned char>(s[o]) << 24) |
               (static_cast<unsigned char>(s[o + 1]) << 16) |
               (static_cast<unsigned char>(s[o + 2]) << 8) | static_cast<unsigned char>(s[o + 3]);
    };
    w = static_cast<int>(be32(16));
    h = static_cast<int>(be32(20));
    return true;
}

fixtures::CasePerturbation known_deviation(int i) {
    return {0.004 * (i + 1), 0.005 + 0.01 * (i % 3), (0.05 + 0.1 * (i % 2)) * kDeg};
}

TEST(Study, KnownDeviationsGiveKnownErrorsTablesAndFiles) {
    const int n = 6;
    const auto cases = fixtures::analytic_cases(n, known_deviation);
    std::atomic<int> evaluated{0};
    StudyOptions opt;
    opt.on_evaluated = [&](const StudyCase&, const DesignStandard&, const TriMesh&,
                           const Evaluation&) { ++evaluated; };
    std::atomic<int> reports{0};
    Progress progress;
    double last = 0.0;
    progress.on_progress = [&](double f, std::string_view) {
        ++reports;
        last = f;
    };
    auto r = run_study(cases, paper_standards(), fixtures::analytic_designer(), opt, progress);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(evaluated, 2 * n);
    EXPECT_EQ(reports, n * 5);  // load + 2 × (design, evaluate) per case
    EXPECT_DOUBLE_EQ(last, 1.0);
    EXPECT_EQ(r->complete_cases, n);
    EXPECT_EQ(r->failed_preparations, 0);
    ASSERT_EQ(r->preparations.size(), 2u * n);
    for (int c = 0; c < n; ++c)
        for (int s = 0; s < 2; ++s) {
            const auto& p = r->at(c, s);
            ASSERT_TRUE(p.ok) << r->case_names[c] << ": " << p.error;
            const auto d = known_deviation(c);
            EXPECT_NEAR(p.parameters[kOcclusalReduction].mean_abs_error, d.occlusal_mm, 0.001) << c;
            EXPECT_NEAR(p.parameters[kShoulderWidth].mean_abs_error, d.width_mm, 0.001) << c;
            EXPECT_NEAR(p.parameters[kConvergence].mean_abs_error, d.convergence_rad, 0.02 * kDeg)
                << c;
            EXPECT_EQ(p.parameters[kShoulderWidth].values.size(), 6u);
            EXPECT_EQ(p.parameters[kConvergence].values.size(), 3u);
            // The inner margin of an analytic preparation is symmetric about the built axis.
            ASSERT_TRUE(p.axis_deviation_rad) << c;
            EXPECT_LT(*p.axis_deviation_rad, 0.05 * kDeg) << c;
        }
    // Statistics: the paper's layout, n cases × 2 standards.
    const auto& w = r->statistics[kShoulderWidth];
    ASSERT_TRUE(w.anova) << w.anova_note;
    EXPECT_EQ(w.anova->df_between, n - 1);
    EXPECT_EQ(w.anova->df_within, n);
    EXPECT_EQ(w.anova->df_total, 2 * n - 1);
    // The cases differ by design and the two standards of a case agree: a clear case effect.
    double expected_ss = 0.0, mean = 0.0;
    for (int c = 0; c < n; ++c) mean += known_deviation(c).width_mm / n;
    for (int c = 0; c < n; ++c)
        expected_ss += 2.0 * std::pow(known_deviation(c).width_mm - mean, 2);
    EXPECT_NEAR(w.anova->ss_between, expected_ss, 0.15 * expected_ss);
    EXPECT_LT(w.anova->p, 0.001);
    ASSERT_TRUE(w.t_test) << w.t_test_note;
    EXPECT_DOUBLE_EQ(w.t_test->equal_variances.df, 2.0 * n - 2.0);
    EXPECT_GT(w.t_test->equal_variances.p, 0.5);  // the standards are built alike: no difference
    EXPECT_NEAR(r->statistics[kConvergence].errors.mean, 0.1 * kDeg, 0.01 * kDeg);

    // Files.
    const auto dir = fixtures::temp_dir("study_report");
    StudyReportOptions ro;
    ro.title = "Analytic study";
    ASSERT_TRUE(write_study_report(*r, dir, ro));
    const std::string csv = read_text(dir / "measurements.csv");
    std::size_t rows = 0, expected_rows = 1;
    for (char ch : csv) rows += ch == '\n';
    for (const auto& p : r->preparations)
        for (const auto& par : p.parameters) expected_rows += par.values.size();
    EXPECT_EQ(rows, expected_rows);
    EXPECT_EQ(csv.rfind("case,standard,parameter,sample,design,measured,error,abs_error\n", 0), 0u);
    EXPECT_NE(csv.find("round-1,2 mm / 1 mm / 6°,convergence_deg,0,6,"), std::string::npos);
    const auto summary = nlohmann::json::parse(read_text(dir / "summary.json"));
    EXPECT_EQ(summary["parameters"]["shoulder_width_mm"]["anova"]["df_between"], n - 1);
    EXPECT_EQ(summary["parameters"]["convergence_deg"]["t_test"]["equal_variances"]["df"],
              2 * n - 2);
    EXPECT_NEAR(summary["parameters"]["convergence_deg"]["error"]["mean"].get<double>(), 0.1,
                0.01);  // degrees
    EXPECT_EQ(summary["preparations"].size(), 2u * n);
    EXPECT_LT(summary["preparations"][0]["axis_deviation_deg"].get<double>(), 0.05);
    const std::string md = read_text(dir / "report.md");
    for (const char* needle :
         {"# Analytic study", "Table 1", "Table 6", "0.0096 ± 0.0108", "0.1201 ± 0.1288",
          "Between groups", "Equal variances not assumed", "fig_convergence.png",
          "axis vs case (°)", "deviates from the cases' own axes by"})
        EXPECT_NE(md.find(needle), std::string::npos) << needle;
    for (int k = 0; k < 3; ++k) {
        int pw = 0, ph = 0;
        ASSERT_TRUE(png_size(dir / figure_file_name(k), pw, ph)) << figure_file_name(k);
        EXPECT_EQ(pw, 1000);
        EXPECT_EQ(ph, 540);
    }
    int json_files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir / "evaluations")) {
        ++json_files;
        EXPECT_TRUE(nlohmann::json::parse(read_text(e.path())).contains("shoulder_width_mm"));
    }
    EXPECT_EQ(json_files, 2 * n);
    // No temporary left behind by the atomic writes.
    for (const auto& e : std::filesystem::directory_iterator(dir))
        EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    std::printf("[ study ] %d cases in %.1f s; report in %s\n", n, r->seconds, dir.c_str());
}

TEST(Study, PapersTwentyCasesOnExactPreparations) {
    // The paper's layout (20 morphologies × 2 standards, df 19/20 and 38) with an exact designer:
    // what remains is the evaluator's own error.
    auto r =
        run_study(fixtures::analytic_cases(20), paper_standards(), fixtures::analytic_designer());
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->complete_cases, 20);
    const char* names[] = {"occlusal (mm)", "shoulder (mm)", "convergence (°)"};
    for (int k = 0; k < 3; ++k) {
        const auto& s = r->statistics[k];
        const double sc = k == kConvergence ? 180.0 / std::numbers::pi : 1.0;
        ASSERT_TRUE(s.anova && s.t_test);
        std::printf(
            "[ exact study ] %-16s error %.5f ± %.5f (max %.5f); ANOVA F %.3f p %.3f; t %.3f df "
            "%.0f p %.3f\n",
            names[k], s.errors.mean * sc, s.errors.sd * sc, s.errors.max * sc, s.anova->f,
            s.anova->p, s.t_test->equal_variances.t, s.t_test->equal_variances.df,
            s.t_test->equal_variances.p);
        EXPECT_EQ(s.anova->df_between, 19);
        EXPECT_EQ(s.anova->df_within, 20);
        EXPECT_EQ(s.anova->df_total, 39);
        EXPECT_DOUBLE_EQ(s.t_test->equal_variances.df, 38.0);
    }
    // Well inside the paper's figures (0.0096 mm, 0.0006 mm, 0.1201°).
    EXPECT_LT(r->statistics[kOcclusalReduction].errors.max, 0.001);
    EXPECT_LT(r->statistics[kShoulderWidth].errors.max, 0.001);
    EXPECT_LT(r->statistics[kConvergence].errors.max, 0.02 * kDeg);
    std::printf("[ exact study ] 40 preparations in %.1f s on 2 threads\n", r->seconds);
}

TEST(Study, FailuresAreRecordedAndLeaveTheCaseOutOfTheTests) {
    auto cases = fixtures::analytic_cases(4);
    cases[1].load = [](const Progress&) -> Result<StudyCaseData> {
        return make_error(ErrorCode::Io, "cannot read crown_2.stl");
    };
    auto designer = fixtures::analytic_designer();
    DesignFunction flaky = [designer](const StudyCase& c, const StudyCaseData& d,
                                      const DesignStandard& s,
                                      const Progress& p) -> Result<TriMesh> {
        if (c.name == "box-3" && s.values.shoulder_width_mm == 0.5)
            return make_error(ErrorCode::SolverFailed, "offset did not converge");
        if (c.name == "round-4" && s.values.shoulder_width_mm == 0.5)
            throw std::runtime_error("designer bug");
        return designer(c, d, s, p);
    };
    auto r = run_study(cases, paper_standards(), flaky);
    ASSERT_TRUE(r) << r.error().message;
    for (const auto& p : r->preparations)
        if (!p.ok)
            std::printf("[ failures ] %s / %s: %s\n", r->case_names[p.case_index].c_str(),
                        r->standards[p.standard_index].name.c_str(), p.error.c_str());
    EXPECT_EQ(r->failed_preparations, 4);  // both of case 2, one of case 3, one of case 4
    EXPECT_EQ(r->complete_cases, 1);
    EXPECT_NE(r->at(1, 0).error.find("crown_2.stl"), std::string::npos);
    EXPECT_NE(r->at(2, 1).error.find("offset did not converge"), std::string::npos);
    EXPECT_TRUE(r->at(2, 0).ok);
    EXPECT_NE(r->at(3, 1).error.find("designer bug"), std::string::npos);
    // One complete case cannot make an ANOVA; the notes say why, the files still get written.
    EXPECT_FALSE(r->statistics[kShoulderWidth].anova);
    EXPECT_FALSE(r->statistics[kShoulderWidth].anova_note.empty());
    EXPECT_EQ(r->statistics[kShoulderWidth].errors.count, 4u);  // the successful preparations
    const auto dir = fixtures::temp_dir("study_failures");
    ASSERT_TRUE(write_study_report(*r, dir));
    const std::string md = read_text(dir / "report.md");
    EXPECT_NE(md.find("4 failed"), std::string::npos);
    EXPECT_NE(md.find("No ANOVA"), std::string::npos);
}

TEST(Study, BadInputAndCancellation) {
    const auto cases = fixtures::analytic_cases(2);
    EXPECT_EQ(run_study({}, paper_standards(), fixtures::analytic_designer()).error().code,
              ErrorCode::InvalidInput);
    EXPECT_EQ(run_study(cases, {}, fixtures::analytic_designer()).error().code,
              ErrorCode::InvalidInput);
    EXPECT_EQ(run_study(cases, paper_standards(), nullptr).error().code, ErrorCode::InvalidInput);
    auto no_load = cases;
    no_load[0].load = nullptr;
    EXPECT_EQ(run_study(no_load, paper_standards(), fixtures::analytic_designer()).error().code,
              ErrorCode::InvalidInput);
    auto partial = paper_standards();
    partial[0].values.convergence_rad.reset();
    EXPECT_EQ(run_study(cases, partial, fixtures::analytic_designer()).error().code,
              ErrorCode::InvalidInput);
    std::atomic<bool> stop{true};
    Progress p;
    p.cancel = &stop;
    EXPECT_EQ(
        run_study(cases, paper_standards(), fixtures::analytic_designer(), {}, p).error().code,
        ErrorCode::Cancelled);
    // An unwritable folder is an Io error.
    const auto file = fixtures::temp_dir("study_io") / "not_a_dir";
    std::ofstream(file) << "x";
    StudyResult empty;
    auto w = write_study_report(empty, file / "sub");
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, ErrorCode::Io);
}

}  // namespace
}  // namespace crownprep::geo
