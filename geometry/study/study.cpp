#include "geometry/study/study.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <numbers>
#include <thread>

#include "geometry/evaluate/metrics_json.h"

namespace crownprep::geo {

std::vector<DesignStandard> paper_standards() {
    constexpr double kDeg = std::numbers::pi / 180.0;
    return {{"2 mm / 1 mm / 6°", DesignValues{2.0, 1.0, 6.0 * kDeg}},
            {"1 mm / 0.5 mm / 4°", DesignValues{1.0, 0.5, 4.0 * kDeg}}};
}

const char* study_parameter_key(int p) {
    switch (p) {
        case kOcclusalReduction:
            return "occlusal_reduction_mm";
        case kShoulderWidth:
            return "shoulder_width_mm";
        case kConvergence:
            return "convergence_deg";
        default:
            return "unknown";
    }
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Progress shared by the workers: a step counter and the phase of the latest step.
class SharedProgress {
  public:
    SharedProgress(const Progress& outer, int total) : outer_(outer), total_(std::max(1, total)) {}
    void step(const std::string& phase) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++done_;
        outer_.report(static_cast<double>(done_) / total_, phase);
    }

  private:
    const Progress& outer_;
    int total_;
    int done_ = 0;
    std::mutex mutex_;
};

PreparationParameter parameter_of(const ParameterStats& s, double design) {
    PreparationParameter p;
    p.values = s.values;
    p.design = design;
    double sum = 0.0;
    for (double v : s.values) sum += std::abs(v - design);
    p.mean_abs_error =
        s.values.empty() ? std::numeric_limits<double>::quiet_NaN() : sum / s.values.size();
    return p;
}

// A callback's exception becomes that step's Error: a worker thread must not let one escape (that
// would terminate the program), and one bad case must not stop the study.
template <class F>
auto guarded(F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Internal, std::string("exception: ") + e.what());
    } catch (...) {
        return make_error(ErrorCode::Internal, "exception of unknown type");
    }
}

// One case: load once, then design and evaluate it with every standard.
void run_case(const StudyCase& sc, int case_index, const std::vector<DesignStandard>& standards,
              const DesignFunction& design, const StudyOptions& opt, const Progress& inner,
              SharedProgress& shared, std::vector<PreparationResult>& out) {
    const std::size_t S = standards.size();
    auto slot = [&](std::size_t s) -> PreparationResult& { return out[case_index * S + s]; };
    for (std::size_t s = 0; s < S; ++s) {
        slot(s).case_index = case_index;
        slot(s).standard_index = static_cast<int>(s);
    }
    auto fail_all = [&](const std::string& why) {
        for (std::size_t s = 0; s < S; ++s) {
            slot(s).ok = false;
            slot(s).error = why;
        }
    };
    auto data = guarded([&] { return sc.load(inner); });
    shared.step(sc.name + ": loaded");
    if (!data) {
        fail_all("loading the case failed: " + data.error().message);
        for (std::size_t s = 0; s < 2 * S; ++s) shared.step(sc.name);
        return;
    }
    auto evaluator =
        PreparationEvaluator::create(data->original, data->pulp ? &*data->pulp : nullptr);
    for (std::size_t s = 0; s < S; ++s) {
        PreparationResult& r = slot(s);
        const DesignStandard& st = standards[s];
        if (inner.cancelled()) return;
        if (!evaluator) {
            r.error =
                "the original tooth cannot be evaluated against: " + evaluator.error().message;
            shared.step(sc.name);
            shared.step(sc.name);
            continue;
        }
        auto t0 = Clock::now();
        auto prepared = guarded([&] { return design(sc, *data, st, inner); });
        r.design_seconds = seconds_since(t0);
        shared.step(sc.name + ": designed " + st.name);
        if (!prepared) {
            r.error = "design failed: " + prepared.error().message;
            shared.step(sc.name);
            continue;
        }
        EvaluateOptions eo = opt.evaluate;
        eo.design = st.values;
        eo.threads = 1;  // the study's parallelism is across cases
        if (opt.evaluate_with_case_axis && data->axis) eo.axis = data->axis;
        t0 = Clock::now();
        auto ev = evaluator->evaluate(*prepared, eo, inner);
        r.evaluate_seconds = seconds_since(t0);
        shared.step(sc.name + ": evaluated " + st.name);
        if (!ev) {
            r.error = "evaluation failed: " + ev.error().message;
            continue;
        }
        const DesignValues& d = st.values;
        r.parameters[kOcclusalReduction] =
            parameter_of(ev->occlusal_reduction, d.occlusal_reduction_mm.value_or(0.0));
        r.parameters[kShoulderWidth] =
            parameter_of(ev->shoulder_width, d.shoulder_width_mm.value_or(0.0));
        r.parameters[kConvergence] = parameter_of(ev->convergence, d.convergence_rad.value_or(0.0));
        r.ok = true;
        for (const auto& p : r.parameters)
            if (p.values.empty()) {
                r.ok = false;
                r.error = "the evaluation measured no value of a parameter";
            }
        r.warnings = ev->report.warnings;
        if (data->axis && data->axis->direction.norm() > 0.0)
            r.axis_deviation_rad = std::acos(
                std::clamp(ev->axis.direction.normalized().dot(data->axis->direction.normalized()),
                           -1.0, 1.0));
        if (opt.keep_metrics_json) r.metrics_json = metrics_json(*ev, -1);
        if (opt.on_evaluated) {
            auto done = guarded([&]() -> Result<void> {
                opt.on_evaluated(sc, st, *prepared, *ev);
                return {};
            });
            if (!done) r.warnings.push_back("on_evaluated: " + done.error().message);
        }
    }
}

}  // namespace

Result<StudyResult> run_study(const std::vector<StudyCase>& cases,
                              const std::vector<DesignStandard>& standards,
                              const DesignFunction& design, const StudyOptions& opt,
                              const Progress& progress) {
    if (cases.empty()) return make_error(ErrorCode::InvalidInput, "study: no cases");
    if (standards.empty()) return make_error(ErrorCode::InvalidInput, "study: no design standards");
    if (!design) return make_error(ErrorCode::InvalidInput, "study: no design function");
    for (std::size_t c = 0; c < cases.size(); ++c)
        if (!cases[c].load)
            return make_error(ErrorCode::InvalidInput, "study: case " + std::to_string(c) + " ('" +
                                                           cases[c].name +
                                                           "') has no load function");
    for (const auto& s : standards)
        if (!s.values.occlusal_reduction_mm || !s.values.shoulder_width_mm ||
            !s.values.convergence_rad)
            return make_error(ErrorCode::InvalidInput,
                              "study: standard '" + s.name + "' lacks one of the three values");

    const auto t0 = Clock::now();
    StudyResult result;
    result.standards = standards;
    for (const auto& c : cases) result.case_names.push_back(c.name);
    result.preparations.resize(cases.size() * standards.size());

    SharedProgress shared(progress, static_cast<int>(cases.size() * (1 + 2 * standards.size())));
    Progress inner;
    inner.cancel = progress.cancel;
    std::atomic<std::size_t> next{0};
    auto worker = [&]() {
        for (std::size_t c = next++; c < cases.size(); c = next++) {
            if (progress.cancelled()) return;
            // A worker thread must not let an exception escape (that would terminate the
            // program): a throwing callback fails its case, like an Error would.
            try {
                run_case(cases[c], static_cast<int>(c), standards, design, opt, inner, shared,
                         result.preparations);
            } catch (const std::exception& e) {
                for (std::size_t s = 0; s < standards.size(); ++s) {
                    auto& r = result.preparations[c * standards.size() + s];
                    r.ok = false;
                    r.error = std::string("exception: ") + e.what();
                }
            }
        }
    };
    const int threads = std::clamp(opt.threads, 1, static_cast<int>(cases.size()));
    if (threads == 1) {
        worker();
    } else {
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
        for (auto& th : pool) th.join();
    }
    if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "study: cancelled");
    compute_study_statistics(result);
    result.seconds = seconds_since(t0);
    return result;
}

void compute_study_statistics(StudyResult& r) {
    const std::size_t C = r.case_names.size(), S = r.standards.size();
    std::vector<char> complete(C, 1);
    r.failed_preparations = 0;
    for (std::size_t c = 0; c < C; ++c)
        for (std::size_t s = 0; s < S; ++s)
            if (!r.preparations[c * S + s].ok) {
                complete[c] = 0;
                ++r.failed_preparations;
            }
    r.complete_cases = static_cast<int>(std::count(complete.begin(), complete.end(), 1));

    for (int p = 0; p < 3; ++p) {
        ParameterStudyStats& st = r.statistics[p];
        st = ParameterStudyStats{};
        std::vector<double> all, single;
        std::vector<std::vector<double>> by_standard(S);
        for (const auto& prep : r.preparations) {
            if (!prep.ok) continue;
            const auto& par = prep.parameters[p];
            all.push_back(par.mean_abs_error);
            by_standard[prep.standard_index].push_back(par.mean_abs_error);
            for (double v : par.values) single.push_back(std::abs(v - par.design));
        }
        st.errors = summarize(all);
        st.measurement_errors = summarize(single);
        for (const auto& v : by_standard) st.errors_by_standard.push_back(summarize(v));

        // ANOVA across morphologies and the t test across standards use complete cases only, so
        // that every case contributes one value per standard (the paper's design).
        std::vector<std::vector<double>> by_case;
        std::vector<std::vector<double>> standard_groups(S);
        for (std::size_t c = 0; c < C; ++c) {
            if (!complete[c]) continue;
            std::vector<double> g;
            for (std::size_t s = 0; s < S; ++s) {
                g.push_back(r.preparations[c * S + s].parameters[p].mean_abs_error);
                standard_groups[s].push_back(g.back());
            }
            by_case.push_back(std::move(g));
        }
        auto anova = one_way_anova(by_case);
        if (anova)
            st.anova = *anova;
        else
            st.anova_note = anova.error().message;
        if (S == 2) {
            auto t = independent_t_test(standard_groups[0], standard_groups[1]);
            if (t)
                st.t_test = *t;
            else
                st.t_test_note = t.error().message;
        } else {
            st.t_test_note = "the t test compares exactly two standards (the study has " +
                             std::to_string(S) + ")";
        }
    }
}

}  // namespace crownprep::geo
