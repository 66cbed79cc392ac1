#include "geometry/study/study_report.h"

// [SECTION] formatting helpers
// [SECTION] measurements.csv
// [SECTION] summary.json
// [SECTION] report.md
// [SECTION] figures and files

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "geometry/io/atomic_file.h"
#include "geometry/study/bar_chart.h"
#include "geometry/study/paper_reference.h"

namespace crownprep::geo {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kDeg = 180.0 / std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// [SECTION] formatting helpers
// ---------------------------------------------------------------------------------------------

/// Convergence is kept in radians and shown in degrees; lengths are mm either way.
double display_scale(int parameter) {
    return parameter == kConvergence ? kDeg : 1.0;
}
const char* unit(int parameter) {
    return parameter == kConvergence ? "°" : "mm";
}
const char* parameter_name(int parameter) {
    return paper_reference()[parameter].name;
}

std::string fmt(const char* f, double v) {
    if (!std::isfinite(v)) return "–";
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}
std::string g4(double v) {
    return fmt("%.4g", v);
}
std::string f4(double v) {
    return fmt("%.4f", v);
}
std::string p3(double v) {
    return fmt("%.3f", v);
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
}

Json number(double v) {
    return std::isfinite(v) ? Json(v) : Json(nullptr);
}

Json summary(const Summary& s, double scale) {
    Json j = Json::object();
    j["n"] = s.count;
    j["mean"] = number(s.mean * scale);
    j["sd"] = number(s.sd * scale);
    j["min"] = number(s.min * scale);
    j["max"] = number(s.max * scale);
    return j;
}

std::string safe_name(const std::string& s) {
    std::string out;
    for (char ch : s)
        out += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_') ? ch : '_';
    return out.empty() ? "case" : out;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] measurements.csv
// ---------------------------------------------------------------------------------------------

}  // namespace

std::string measurements_csv(const StudyResult& st) {
    std::ostringstream out;
    out << "case,standard,parameter,sample,design,measured,error,abs_error\n";
    char buf[256];
    for (const auto& p : st.preparations) {
        if (!p.ok) continue;
        for (int k = 0; k < 3; ++k) {
            const auto& par = p.parameters[k];
            const double s = display_scale(k);
            for (std::size_t i = 0; i < par.values.size(); ++i) {
                const double m = par.values[i] * s, d = par.design * s;
                std::snprintf(buf, sizeof buf, ",%zu,%.10g,%.10g,%.10g,%.10g\n", i, d, m, m - d,
                              std::abs(m - d));
                out << csv_field(st.case_names[p.case_index]) << ','
                    << csv_field(st.standards[p.standard_index].name) << ','
                    << study_parameter_key(k) << buf;
            }
        }
    }
    return out.str();
}

// ---------------------------------------------------------------------------------------------
// [SECTION] summary.json
// ---------------------------------------------------------------------------------------------

namespace {

Json anova_json(const AnovaTable& a, double scale) {
    const double s2 = scale * scale;  // sums of squares of the errors scale quadratically
    Json j = Json::object();
    j["ss_between"] = number(a.ss_between * s2);
    j["ss_within"] = number(a.ss_within * s2);
    j["ss_total"] = number(a.ss_total * s2);
    j["df_between"] = a.df_between;
    j["df_within"] = a.df_within;
    j["df_total"] = a.df_total;
    j["ms_between"] = number(a.ms_between * s2);
    j["ms_within"] = number(a.ms_within * s2);
    j["f"] = number(a.f);
    j["p"] = number(a.p);
    return j;
}

Json t_row_json(const TTestRow& r, double scale) {
    Json j = Json::object();
    j["t"] = number(r.t);
    j["df"] = number(r.df);
    j["p"] = number(r.p);
    j["mean_difference"] = number(r.mean_difference * scale);
    j["se_difference"] = number(r.se_difference * scale);
    return j;
}

}  // namespace

std::string summary_json(const StudyResult& st) {
    Json j = Json::object();
    j["cases"] = st.case_names;
    Json standards = Json::array();
    for (const auto& s : st.standards) {
        Json o = Json::object();
        o["name"] = s.name;
        o["occlusal_reduction_mm"] = number(s.values.occlusal_reduction_mm.value_or(NAN));
        o["shoulder_width_mm"] = number(s.values.shoulder_width_mm.value_or(NAN));
        o["convergence_deg"] = number(s.values.convergence_rad.value_or(NAN) * kDeg);
        standards.push_back(std::move(o));
    }
    j["standards"] = std::move(standards);
    j["complete_cases"] = st.complete_cases;
    j["failed_preparations"] = st.failed_preparations;
    j["seconds"] = number(st.seconds);
    Json preps = Json::array();
    for (const auto& p : st.preparations) {
        Json o = Json::object();
        o["case"] = st.case_names[p.case_index];
        o["standard"] = st.standards[p.standard_index].name;
        o["ok"] = p.ok;
        if (!p.ok) o["error"] = p.error;
        if (p.ok)
            for (int k = 0; k < 3; ++k) {
                Json e = Json::object();
                e["mean_abs_error"] = number(p.parameters[k].mean_abs_error * display_scale(k));
                e["measurements"] = p.parameters[k].values.size();
                o[study_parameter_key(k)] = std::move(e);
            }
        o["design_seconds"] = number(p.design_seconds);
        o["evaluate_seconds"] = number(p.evaluate_seconds);
        if (p.axis_deviation_rad) o["axis_deviation_deg"] = number(*p.axis_deviation_rad * kDeg);
        if (!p.warnings.empty()) o["warnings"] = p.warnings;
        preps.push_back(std::move(o));
    }
    j["preparations"] = std::move(preps);
    Json params = Json::object();
    for (int k = 0; k < 3; ++k) {
        const auto& s = st.statistics[k];
        const double sc = display_scale(k);
        Json o = Json::object();
        o["error"] = summary(s.errors, sc);
        o["measurement_error"] = summary(s.measurement_errors, sc);
        Json by = Json::array();
        for (const auto& b : s.errors_by_standard) by.push_back(summary(b, sc));
        o["error_by_standard"] = std::move(by);
        if (s.anova)
            o["anova"] = anova_json(*s.anova, sc);
        else
            o["anova"] = Json{{"note", s.anova_note}};
        if (s.t_test) {
            Json t = Json::object();
            t["levene"] = Json{{"f", number(s.t_test->levene.f)},
                               {"df1", s.t_test->levene.df1},
                               {"df2", s.t_test->levene.df2},
                               {"p", number(s.t_test->levene.p)}};
            t["equal_variances"] = t_row_json(s.t_test->equal_variances, sc);
            t["unequal_variances"] = t_row_json(s.t_test->unequal_variances, sc);
            o["t_test"] = std::move(t);
        } else {
            o["t_test"] = Json{{"note", s.t_test_note}};
        }
        const auto& pr = paper_reference()[k];
        o["paper"] = Json{{"mean", pr.mean},
                          {"sd", pr.sd},
                          {"min", pr.min},
                          {"max", pr.max},
                          {"anova_f", pr.anova.f},
                          {"anova_p", pr.anova.p},
                          {"levene_f", pr.t_test.levene_f},
                          {"levene_p", pr.t_test.levene_p},
                          {"t", pr.t_test.t},
                          {"t_p", pr.t_test.p_equal}};
        params[study_parameter_key(k)] = std::move(o);
    }
    j["parameters"] = std::move(params);
    return j.dump(2);
}

// ---------------------------------------------------------------------------------------------
// [SECTION] report.md
// ---------------------------------------------------------------------------------------------

const char* figure_file_name(int parameter) {
    switch (parameter) {
        case kOcclusalReduction:
            return "fig_occlusal_reduction.png";
        case kShoulderWidth:
            return "fig_shoulder_width.png";
        default:
            return "fig_convergence.png";
    }
}

namespace {

std::string mean_sd(const Summary& s, double scale) {
    return f4(s.mean * scale) + " ± " + f4(s.sd * scale);
}

void error_table(std::ostringstream& md, const StudyResult& st) {
    md << "| parameter | crownprep error, mean ± sd | min | max | paper, mean ± sd | paper min | "
          "paper max |\n"
          "|---|---|---|---|---|---|---|\n";
    for (int k = 0; k < 3; ++k) {
        const auto& s = st.statistics[k].errors;
        const double sc = display_scale(k);
        const auto& pr = paper_reference()[k];
        md << "| " << parameter_name(k) << " (" << unit(k) << ") | " << mean_sd(s, sc) << " | "
           << f4(s.min * sc) << " | " << f4(s.max * sc) << " | " << f4(pr.mean) << " ± "
           << f4(pr.sd) << " | " << f4(pr.min) << " | " << f4(pr.max) << " |\n";
    }
}

}  // namespace

std::string report_markdown(const StudyResult& st, const StudyReportOptions& opt) {
    std::ostringstream md;
    const std::size_t C = st.case_names.size(), S = st.standards.size();
    md << "# " << opt.title << "\n\n";
    if (!opt.description.empty()) md << opt.description << "\n\n";
    md << C << " cases × " << S << " design standards = " << st.preparations.size()
       << " preparations";
    if (st.failed_preparations > 0)
        md << " (" << st.failed_preparations << " failed; " << st.complete_cases
           << " complete cases enter the tests)";
    md << ", " << fmt("%.1f", st.seconds) << " s. Standards:";
    for (const auto& s : st.standards) md << " " << s.name << ";";
    md << "\n\nEach preparation was measured by crownprep's independent evaluator (the paper's "
          "method: the axis from "
          "the inner margin of the shoulder, occlusal depth by rays parallel to the axis, shoulder "
          "width and "
          "convergence in three sections 60° apart). In the statistics each preparation "
          "contributes one error value "
          "per parameter: the mean absolute error of its measurements (the paper's design: "
       << C << " cases × " << S << " standards).\n\n";
    {
        std::vector<double> dev;
        for (const auto& p : st.preparations)
            if (p.ok && p.axis_deviation_rad) dev.push_back(*p.axis_deviation_rad * kDeg);
        if (!dev.empty()) {
            const Summary d = summarize(dev);
            md << "The axis the evaluator used deviates from the cases' own axes by " << f4(d.mean)
               << " ± " << f4(d.sd) << "° (max " << f4(d.max)
               << "°). A tilt θ changes an occlusal depth measured on a slope of angle α by about "
                  "depth·θ·tan α, so with the inner-margin axis part of the occlusal error is the "
                  "difference between the two axes, not a defect of the preparation.\n\n";
        }
    }

    md << "## Error statistics (paper: Results, Figs 10–12)\n\n";
    error_table(md, st);
    md << "\nEvery single measurement (occlusal samples, six widths and three angles per "
          "preparation):\n\n"
          "| parameter | measurements | mean ± sd | max |\n|---|---|---|---|\n";
    for (int k = 0; k < 3; ++k) {
        const auto& s = st.statistics[k].measurement_errors;
        const double sc = display_scale(k);
        md << "| " << parameter_name(k) << " (" << unit(k) << ") | " << s.count << " | "
           << mean_sd(s, sc) << " | " << f4(s.max * sc) << " |\n";
    }
    md << "\nPer standard:\n\n| parameter |";
    for (const auto& s : st.standards) md << " " << s.name << " |";
    md << "\n|---|";
    for (std::size_t s = 0; s < S; ++s) md << "---|";
    md << "\n";
    for (int k = 0; k < 3; ++k) {
        md << "| " << parameter_name(k) << " (" << unit(k) << ") |";
        for (const auto& b : st.statistics[k].errors_by_standard)
            md << " " << mean_sd(b, display_scale(k)) << " |";
        md << "\n";
    }

    md << "\n## One-way ANOVA of the errors across tooth morphologies (paper: Tables 1, 3, 5)\n";
    for (int k : {kOcclusalReduction, kConvergence, kShoulderWidth}) {
        const auto& s = st.statistics[k];
        const auto& pa = paper_reference()[k].anova;
        const double s2 = display_scale(k) * display_scale(k);
        md << "\n### " << parameter_name(k) << " (" << unit(k)
           << ", squared for the sums of squares; paper Table " << pa.table << ")\n\n";
        if (!s.anova) {
            md << "No ANOVA: " << s.anova_note << "\n";
            continue;
        }
        const auto& a = *s.anova;
        md << "| | Sum of squares | df | Mean square | F | Sig. | paper: Sum of squares | df | "
              "Mean square | F | Sig. "
              "|\n|---|---|---|---|---|---|---|---|---|---|---|\n";
        md << "| Between groups | " << g4(a.ss_between * s2) << " | " << a.df_between << " | "
           << g4(a.ms_between * s2) << " | " << p3(a.f) << " | " << p3(a.p) << " | "
           << fmt("%.3f", pa.ss_between) << " | " << pa.df_between << " | "
           << fmt("%.3f", pa.ms_between) << " | " << p3(pa.f) << " | " << p3(pa.p) << " |\n";
        md << "| Within groups | " << g4(a.ss_within * s2) << " | " << a.df_within << " | "
           << g4(a.ms_within * s2) << " | | | " << fmt("%.3f", pa.ss_within) << " | "
           << pa.df_within << " | " << fmt("%.3f", pa.ms_within) << " | | |\n";
        md << "| Total | " << g4(a.ss_total * s2) << " | " << a.df_total << " | | | | "
           << fmt("%.3f", pa.ss_total) << " | " << pa.df_total << " | | | |\n";
        md << "\n"
           << (a.p > 0.05 ? "No significant difference" : "A significant difference")
           << " between morphologies (P " << (a.p > 0.05 ? "> " : "≤ ") << "0.05).\n";
    }

    md << "\n## Levene's test and the independent-samples t test across the two standards (paper: "
          "Tables 2, 4, "
          "6)\n";
    for (int k : {kOcclusalReduction, kConvergence, kShoulderWidth}) {
        const auto& s = st.statistics[k];
        const auto& pt = paper_reference()[k].t_test;
        const double sc = display_scale(k);
        md << "\n### " << parameter_name(k) << " (" << unit(k) << "; paper Table " << pt.table
           << ")\n\n";
        if (!s.t_test) {
            md << "No t test: " << s.t_test_note << "\n";
            continue;
        }
        const auto& t = *s.t_test;
        md << "| | Levene F | Sig. | t | df | Sig. (2-tailed) | Mean difference | Std. error "
              "difference |\n"
              "|---|---|---|---|---|---|---|---|\n";
        md << "| Equal variances assumed | " << p3(t.levene.f) << " | " << p3(t.levene.p) << " | "
           << p3(t.equal_variances.t) << " | " << fmt("%.0f", t.equal_variances.df) << " | "
           << p3(t.equal_variances.p) << " | "
           << fmt("%.7f", t.equal_variances.mean_difference * sc) << " | "
           << fmt("%.7f", t.equal_variances.se_difference * sc) << " |\n";
        md << "| Equal variances not assumed | | | " << p3(t.unequal_variances.t) << " | "
           << fmt("%.3f", t.unequal_variances.df) << " | " << p3(t.unequal_variances.p) << " | "
           << fmt("%.7f", t.unequal_variances.mean_difference * sc) << " | "
           << fmt("%.7f", t.unequal_variances.se_difference * sc) << " |\n";
        md << "| paper: equal variances assumed | " << p3(pt.levene_f) << " | " << p3(pt.levene_p)
           << " | " << p3(pt.t) << " | " << fmt("%.0f", pt.df_equal) << " | " << p3(pt.p_equal)
           << " | " << fmt("%.7f", pt.mean_difference) << " | " << fmt("%.7f", pt.se_difference)
           << " |\n";
        md << "| paper: not assumed | | | " << p3(pt.t) << " | " << fmt("%.3f", pt.df_unequal)
           << " | " << p3(pt.p_unequal) << " | " << fmt("%.7f", pt.mean_difference) << " | "
           << fmt("%.7f", pt.se_difference) << " |\n";
        md << "\n"
           << (t.equal_variances.p > 0.05 ? "No significant difference"
                                          : "A significant difference")
           << " between the standards (P " << (t.equal_variances.p > 0.05 ? "> " : "≤ ")
           << "0.05).\n";
    }

    if (opt.plots) {
        md << "\n## Figures\n\n";
        for (int k = 0; k < 3; ++k)
            md << "![" << parameter_name(k) << " error per case](" << figure_file_name(k)
               << ")\n\n";
    }

    md << "## Preparations\n\n| # | case | standard | occlusal (mm) | shoulder (mm) | convergence "
          "(°) | axis vs case (°) | design s | "
          "evaluate s | note |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : st.preparations) {
        md << "| " << p.case_index + 1 << " | " << st.case_names[p.case_index] << " | "
           << st.standards[p.standard_index].name << " | ";
        if (p.ok)
            md << f4(p.parameters[0].mean_abs_error) << " | " << f4(p.parameters[1].mean_abs_error)
               << " | " << f4(p.parameters[2].mean_abs_error * kDeg) << " | ";
        else
            md << "– | – | – | ";
        md << (p.axis_deviation_rad ? fmt("%.3f", *p.axis_deviation_rad * kDeg) : "–") << " | ";
        md << fmt("%.2f", p.design_seconds) << " | " << fmt("%.2f", p.evaluate_seconds) << " | ";
        std::string note = p.ok ? (p.warnings.empty() ? "" : p.warnings.front()) : p.error;
        for (char& ch : note)
            if (ch == '|' || ch == '\n') ch = ' ';
        md << note << " |\n";
    }
    return md.str();
}

std::string comparison_markdown(
    const std::vector<std::pair<std::string, const StudyResult*>>& studies) {
    std::ostringstream md;
    md << "| parameter |";
    for (const auto& [name, s] : studies) md << " " << name << ": mean ± sd (max) |";
    md << " paper: mean ± sd (max) |\n|---|";
    for (std::size_t i = 0; i <= studies.size(); ++i) md << "---|";
    md << "\n";
    for (int k = 0; k < 3; ++k) {
        md << "| " << parameter_name(k) << " (" << unit(k) << ") |";
        for (const auto& [name, s] : studies) {
            const auto& e = s->statistics[k].errors;
            md << " " << mean_sd(e, display_scale(k)) << " (" << f4(e.max * display_scale(k))
               << ") |";
        }
        const auto& pr = paper_reference()[k];
        md << " " << f4(pr.mean) << " ± " << f4(pr.sd) << " (" << f4(pr.max) << ") |\n";
    }
    return md.str();
}

// ---------------------------------------------------------------------------------------------
// [SECTION] figures and files
// ---------------------------------------------------------------------------------------------

namespace {

PlotCanvas error_figure(const StudyResult& st, int k) {
    static const Rgb kColours[] = {{54, 104, 168}, {222, 132, 48}, {84, 160, 84}, {170, 70, 150}};
    BarChart ch;
    const auto& pr = paper_reference()[k];
    ch.title = std::string("Fig ") + std::to_string(pr.figure) + " analogue: " + pr.name +
               " error per case";
    ch.x_label = "case";
    ch.y_label = std::string("mean absolute error (") + unit(k) + ")";
    const double sc = display_scale(k);
    for (std::size_t c = 0; c < st.case_names.size(); ++c)
        ch.categories.push_back(std::to_string(c + 1));
    for (std::size_t s = 0; s < st.standards.size(); ++s) {
        BarSeries ser;
        ser.name = st.standards[s].name;
        ser.colour = kColours[s % 4];
        for (std::size_t c = 0; c < st.case_names.size(); ++c) {
            const auto& p = st.at(static_cast<int>(c), static_cast<int>(s));
            ser.values.push_back(p.ok ? p.parameters[k].mean_abs_error * sc : NAN);
        }
        ch.series.push_back(std::move(ser));
    }
    ch.reference_lines.push_back({st.statistics[k].errors.mean * sc,
                                  "crownprep mean " + f4(st.statistics[k].errors.mean * sc)});
    ch.reference_lines.push_back({pr.mean, "paper mean " + f4(pr.mean)});
    return render_bar_chart(ch);
}

}  // namespace

Result<void> write_study_report(const StudyResult& st, const std::filesystem::path& dir,
                                const StudyReportOptions& opt) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        return make_error(ErrorCode::Io, "study: cannot create the output folder '" + dir.string() +
                                             "': " + ec.message());
    if (auto r = write_text_atomically(dir / "measurements.csv", measurements_csv(st)); !r)
        return r;
    if (auto r = write_text_atomically(dir / "summary.json", summary_json(st)); !r) return r;
    if (opt.plots)
        for (int k = 0; k < 3; ++k)
            if (auto r = error_figure(st, k).write_png(dir / figure_file_name(k)); !r) return r;
    if (opt.evaluations) {
        bool any = false;
        for (const auto& p : st.preparations) any = any || !p.metrics_json.empty();
        if (any) {
            std::filesystem::create_directories(dir / "evaluations", ec);
            if (ec)
                return make_error(ErrorCode::Io, "study: cannot create '" +
                                                     (dir / "evaluations").string() +
                                                     "': " + ec.message());
            for (const auto& p : st.preparations) {
                if (p.metrics_json.empty()) continue;
                const auto name = safe_name(st.case_names[p.case_index]) + "__std" +
                                  std::to_string(p.standard_index) + ".json";
                if (auto r = write_text_atomically(dir / "evaluations" / name, p.metrics_json); !r)
                    return r;
            }
        }
    }
    // The report last: its presence says the folder is complete.
    return write_text_atomically(dir / "report.md", report_markdown(st, opt));
}

}  // namespace crownprep::geo
