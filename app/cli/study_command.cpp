// crownprep study: the paper's accuracy study (Tables 1-6, Figs 10-12) on generated sample
// morphologies and on real crowns: each case designed with both of the paper's standards by the
// preparation stage, each preparation measured by the independent evaluator.

#include <any>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

#include "app/case/parameters.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"
#include "app/cli/stage_flags.h"
#include "geometry/io/atomic_file.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/study/study.h"
#include "geometry/study/study_cases.h"
#include "geometry/study/study_report.h"

namespace crownprep::cli {

namespace {

/// The design callback: the case's tooth, margin and axis, the table's design parameters (fissure
/// smoothing, margin type: the command's flags) with the standard's three values.
geo::DesignFunction designer(const app::ParameterValues& values) {
    return
        [values](const geo::StudyCase& c, const geo::StudyCaseData& d, const geo::DesignStandard& s,
                 const geo::Progress& progress) -> geo::Result<geo::TriMesh> {
            geo::PreparationInput in;
            in.tooth = &d.original;
            if (d.pulp) in.pulp = &*d.pulp;
            if (const auto* m = std::any_cast<geo::SampleCaseInput>(&d.designer_input)) {
                in.margin = (*m)->gingival_margin;
                in.axis = geo::Axis{(*m)->axis_origin, (*m)->axis_direction};
            } else if (const auto* r = std::any_cast<geo::RealCrownInput>(&d.designer_input)) {
                in.margin = r->margin;
                in.axis = r->axis;
            } else {
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       c.name + ": no margin and axis to design on");
            }
            geo::PreparationParams p = app::preparation_params(values);
            if (s.values.occlusal_reduction_mm)
                p.occlusal_reduction_mm = *s.values.occlusal_reduction_mm;
            if (s.values.shoulder_width_mm) p.shoulder_width_mm = *s.values.shoulder_width_mm;
            if (s.values.convergence_rad) p.convergence_rad = *s.values.convergence_rad;
            auto design = geo::design_preparation(in, p, progress);
            if (!design) return design.error();
            return geo::build_trimesh(design->mesh);
        };
}

/// Progress on stderr, one line per whole percent.
geo::Progress progress_printer(const std::string& what, bool quiet) {
    geo::Progress p;
    if (quiet) return p;
    auto last = std::make_shared<int>(-1);
    auto mutex = std::make_shared<std::mutex>();
    p.on_progress = [what, last, mutex](double f, std::string_view) {
        std::lock_guard lock(*mutex);
        const int pct = static_cast<int>(std::floor(f * 100.0));
        if (pct == *last) return;
        *last = pct;
        std::fprintf(stderr, "\rcrownprep study: %s %3d %%", what.c_str(), pct);
        if (pct >= 100) std::fprintf(stderr, "\n");
    };
    return p;
}

void print_summary(const std::string& title, const geo::StudyResult& r) {
    std::printf("%s: %zu cases x %zu standards, %d failed, %.0f s\n", title.c_str(),
                r.case_names.size(), r.standards.size(), r.failed_preparations, r.seconds);
    for (int k = 0; k < 3; ++k) {
        const auto& e = r.statistics[static_cast<std::size_t>(k)].errors;
        const double scale = k == geo::kConvergence ? 180.0 / M_PI : 1.0;
        std::printf("  %-22s error %.4f +- %.4f (min %.4f, max %.4f)\n",
                    geo::study_parameter_key(k), e.mean * scale, e.sd * scale, e.min * scale,
                    e.max * scale);
    }
}

}  // namespace

int study_command(const Args& args) {
    const std::string usage =
        "usage: crownprep study --out DIR [--cases 20] [--seed S] [--standards paper] [--real "
        "DIR]\n"
        "                       [--threads 2] [--quiet] [design flags]\n"
        "  The paper's accuracy study: N generated lower-first-molar morphologies (seeds "
        "S..S+N-1),\n"
        "  each prepared with both of the paper's standards (2 mm / 1 mm / 6 deg and 1 mm / 0.5 mm "
        "/\n"
        "  4 deg) and measured by the independent evaluator. Writes DIR/measurements.csv,\n"
        "  DIR/summary.json, DIR/report.md (error statistics, one-way ANOVA across morphologies,\n"
        "  Levene + independent t tests across the standards, beside the paper's tables) and the\n"
        "  figures as PNG. --real DIR runs the same study on real premolar and molar crowns\n"
        "  (sjtu naming ...FDI=34..47; margin 1.5 mm above the cervical end) into OUT/real, the\n"
        "  samples into OUT/sample, and both side by side in OUT/comparison.md (--cases 0: real "
        "only).\n" +
        parameter_flags_help(app::StageId::Preparation) +
        "  exit codes: 0 ok, 1 usage, 2 bad input, 3 failure";
    auto with_value = parameter_flags(app::StageId::Preparation);
    with_value.insert({"--out", "--cases", "--seed", "--standards", "--real", "--threads"});
    auto parsed = parse_args(args, with_value, {"--help", "--quiet"});
    if (!parsed) return fail("study", parsed.error().message + "\n" + usage, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage.c_str());
        return kExitOk;
    }
    if (!parsed->get("--out") || !parsed->positional.empty())
        return fail("study", "--out is required\n" + usage, kExitUsage);
    if (auto s = parsed->get("--standards"); s && *s != "paper")
        return fail("study", "--standards: only 'paper' (the paper's two standards) is known",
                    kExitUsage);
    unsigned long long cases = 20, seed = 1, threads = 2;
    for (auto [flag, target] : {std::pair{"--cases", &cases}, std::pair{"--seed", &seed},
                                std::pair{"--threads", &threads}}) {
        if (auto v = parsed->get(flag)) {
            auto n = parse_count(*v, flag);
            if (!n) return fail("study", n.error().message, kExitUsage);
            *target = *n;
        }
    }
    if (cases > 1000) return fail("study", "--cases: at most 1000", kExitUsage);
    if (threads < 1 || threads > 64) return fail("study", "--threads: 1 to 64", kExitUsage);
    app::ParameterValues values;
    if (auto ok = read_parameter_flags(*parsed, app::StageId::Preparation, values); !ok)
        return fail("study", ok.error().message, kExitUsage);
    const std::filesystem::path out = *parsed->get("--out");
    const auto real_dir = parsed->get("--real");
    if (real_dir) {
        if (auto ok = check_output_folder("--out", out, {{"--real", *real_dir}}); !ok)
            return fail("study", ok.error());
    }
    if (cases == 0 && !real_dir)
        return fail("study", "--cases 0 and no --real: nothing to study", kExitUsage);

    geo::StudyOptions opt;
    opt.threads = static_cast<int>(threads);
    const bool quiet = parsed->has("--quiet");
    const auto design = designer(values);
    const auto standards = geo::paper_standards();

    std::optional<geo::StudyResult> sample, real;
    if (cases > 0) {
        auto r = geo::run_study(geo::sample_molar_cases(static_cast<int>(cases), seed), standards,
                                design, opt, progress_printer("sample morphologies", quiet));
        if (!r) return fail("study", r.error());
        sample = std::move(*r);
        geo::StudyReportOptions ro;
        ro.title = "Accuracy study: " + std::to_string(cases) + " sample morphologies";
        ro.description =
            "Generated lower first molars (crownprep sample, seeds " + std::to_string(seed) + "-" +
            std::to_string(seed + cases - 1) +
            "), prepared by crownprep's designer on the true margin and axis, measured by the "
            "independent evaluator (inner-margin axis, the paper's method).";
        if (auto w = geo::write_study_report(*sample, real_dir ? out / "sample" : out, ro); !w)
            return fail("study", w.error());
        print_summary("sample morphologies", *sample);
    }
    if (real_dir) {
        auto files = geo::premolar_and_molar_crowns(*real_dir);
        if (!files) return fail("study", files.error());
        auto r = geo::run_study(geo::real_crown_cases(*files), standards, design, opt,
                                progress_printer("real crowns", quiet));
        if (!r) return fail("study", r.error());
        real = std::move(*r);
        geo::StudyReportOptions ro;
        ro.title = "Accuracy study: " + std::to_string(files->size()) + " real crowns";
        ro.description =
            "Real lower premolar and molar crowns from " + *real_dir +
            ", margin 1.5 mm above the cervical end, axis along the crown's occlusal direction.";
        if (auto w = geo::write_study_report(*real, cases > 0 ? out / "real" : out, ro); !w)
            return fail("study", w.error());
        print_summary("real crowns", *real);
        if (sample) {
            const std::string md = geo::comparison_markdown(
                {{"Sample morphologies", &*sample}, {"Real crowns", &*real}});
            if (auto w = geo::write_text_atomically(out / "comparison.md", md); !w)
                return fail("study", w.error());
        }
    }
    return kExitOk;
}

}  // namespace crownprep::cli
