#pragma once
// The accuracy study (paper: Results, Tables 1–6, Figs 10–12): N cases (tooth morphologies) ×
// design standards, each preparation designed by a callback and measured by the independent
// evaluator; then the error statistics, the one-way ANOVA of the errors across morphologies and
// Levene's test + the independent-samples t test across the two standards.
//
// Generic: the cases (the sample morphologies, real crowns, analytic teeth) and the designer
// (crownprep's prep stage, another CAD's output read from disk, an analytic builder) are
// callbacks, so `crownprep study` and the tests are thin.

#include <any>
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/design_values.h"
#include "geometry/evaluate/evaluation.h"
#include "geometry/evaluate/preparation_evaluator.h"
#include "geometry/stats/anova.h"
#include "geometry/stats/descriptive.h"
#include "geometry/stats/t_test.h"

namespace crownprep::geo {

/// A design standard: a name and the three targets.
struct DesignStandard {
    std::string name;
    DesignValues values;
};

/// The paper's two standards: "2 mm / 1 mm / 6°" and "1 mm / 0.5 mm / 4°".
std::vector<DesignStandard> paper_standards();

/// What one case yields for the designer and the evaluator.
struct StudyCaseData {
    TriMesh original;             ///< the tooth before preparation (closed)
    std::optional<TriMesh> pulp;  ///< for the pulp distance, when known
    std::optional<Axis> axis;     ///< the case's own long axis (for the designer)
    std::any designer_input;      ///< anything else the design callback needs (margin, crown/root)
};

/// One case: a name (a morphology, a patient's tooth) and how to load it. `load` is called once,
/// from a worker thread; it must be thread-safe with respect to the other cases' loads.
struct StudyCase {
    std::string name;
    std::function<Result<StudyCaseData>(const Progress&)> load;
};

/// Designs one preparation: (case, its data, standard) → the prepared tooth (closed mesh), or an
/// error (recorded for that preparation; the study goes on). Called from worker threads.
using DesignFunction = std::function<Result<TriMesh>(const StudyCase&, const StudyCaseData&,
                                                     const DesignStandard&, const Progress&)>;

/// Called after each evaluation (from a worker thread: must be thread-safe), e.g. to save the
/// prepared mesh beside the report.
using EvaluatedFunction = std::function<void(const StudyCase&, const DesignStandard&,
                                             const TriMesh& prepared, const Evaluation&)>;

struct StudyOptions {
    int threads = 2;           ///< cases run in parallel (the target machine has 2 cores)
    EvaluateOptions evaluate;  ///< `design` is set per standard; `axis` per case when asked below
    /// Give the evaluator the case's axis instead of letting it find the axis from the inner
    /// margin (the paper's method, the default: an independent measurement).
    bool evaluate_with_case_axis = false;
    bool keep_metrics_json = true;  ///< keep each preparation's METRICS.json text (for browsing)
    EvaluatedFunction on_evaluated;
};

/// One measured parameter of one preparation.
struct PreparationParameter {
    std::vector<double> values;  ///< measurements (mm or rad)
    double design = 0.0;
    /// The preparation's one error value: the mean absolute error of its measurements.
    double mean_abs_error = 0.0;
};

/// The result of one (case, standard) preparation.
struct PreparationResult {
    int case_index = 0;
    int standard_index = 0;
    bool ok = false;
    std::string error;  ///< why not (the design or the evaluation failed)
    /// occlusal reduction (mm), shoulder width (mm), convergence (rad)
    std::array<PreparationParameter, 3> parameters;
    std::string metrics_json;  ///< the evaluation's METRICS.json (StudyOptions::keep_metrics_json)
    std::vector<std::string> warnings;
    double design_seconds = 0.0;
    double evaluate_seconds = 0.0;
    /// Angle (rad) between the axis the evaluator used and the case's own axis (when the case
    /// has one): the inner-margin axis of the paper's method need not be the designer's axis,
    /// and a tilt of θ changes a depth measured on a slope of angle α by ~depth·θ·tan α.
    std::optional<double> axis_deviation_rad;
};

enum StudyParameter { kOcclusalReduction = 0, kShoulderWidth = 1, kConvergence = 2 };
/// "occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg" (the METRICS.json keys).
const char* study_parameter_key(int parameter);

/// The statistics of one parameter over the study.
struct ParameterStudyStats {
    Summary errors;              ///< over preparations: one mean-absolute-error value each
    Summary measurement_errors;  ///< over every single measurement's absolute error
    std::vector<Summary> errors_by_standard;
    std::optional<AnovaTable> anova;         ///< the errors grouped by case (complete cases only)
    std::string anova_note;                  ///< why there is none
    std::optional<IndependentTTest> t_test;  ///< standard 0 vs standard 1 (complete cases only)
    std::string t_test_note;
};

struct StudyResult {
    std::vector<std::string> case_names;
    std::vector<DesignStandard> standards;
    std::vector<PreparationResult> preparations;  ///< case-major: case · #standards + standard
    std::array<ParameterStudyStats, 3> statistics;
    int complete_cases = 0;  ///< cases whose every preparation succeeded (used by the statistics)
    int failed_preparations = 0;
    double seconds = 0.0;

    const PreparationResult& at(int case_index, int standard_index) const {
        return preparations[static_cast<std::size_t>(case_index) * standards.size() +
                            standard_index];
    }
};

/// Runs the study: loads each case, designs it with every standard, evaluates each preparation
/// against its standard, then computes the statistics (compute_study_statistics). Cases run on
/// `threads` threads; progress counts steps (load, design, evaluate); cancellation is checked
/// between steps and passed to the callbacks. A failing case or preparation is recorded, not fatal.
/// Errors: InvalidInput (no case, no standard, a case without a load function, no designer),
/// Cancelled.
[[nodiscard]] Result<StudyResult> run_study(const std::vector<StudyCase>& cases,
                                            const std::vector<DesignStandard>& standards,
                                            const DesignFunction& design,
                                            const StudyOptions& options = {},
                                            const Progress& progress = {});

/// Fills `result.statistics`, `complete_cases` and `failed_preparations` from the preparations:
/// error summaries; the one-way ANOVA of the per-preparation errors grouped by case (k cases,
/// one value per standard: df k − 1 between, k·(S − 1) within); with exactly two standards,
/// Levene's test and the independent-samples t test of standard 0's errors against standard 1's.
/// Only complete cases enter the ANOVA and the t test.
void compute_study_statistics(StudyResult& result);

}  // namespace crownprep::geo
