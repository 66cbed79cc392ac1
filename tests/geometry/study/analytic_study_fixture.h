#pragma once
// Analytic study cases for the study's tests: teeth of varied size and outline, designed by the
// analytic preparation builder (tests/geometry/evaluate/analytic_prep_fixture.h) with the
// standard's values plus a known per-case perturbation, so the study's errors are known.

#include <any>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "geometry/evaluate/analytic_prep_fixture.h"
#include "geometry/study/study.h"

namespace crownprep::fixtures {

/// Deliberate design deviations of one case (added to the standard's values).
struct CasePerturbation {
    double occlusal_mm = 0.0;
    double width_mm = 0.0;
    double convergence_rad = 0.0;
};

struct AnalyticCaseInput {
    AnalyticPrepParams params;  ///< the morphology (outline, size, frame); design values ignored
    CasePerturbation perturbation;
};

/// `n` morphologies: circles, ellipses and rounded rectangles of 4.5–5.7 mm half-size, some in a
/// tilted +y-up frame; perturbation(i) gives case i's deviation (default none).
inline std::vector<geo::StudyCase> analytic_cases(int n,
                                                  CasePerturbation (*perturbation)(int) = nullptr,
                                                  int columns = 160, double row_spacing_mm = 0.15) {
    std::vector<geo::StudyCase> cases;
    for (int i = 0; i < n; ++i) {
        AnalyticCaseInput in;
        auto& p = in.params;
        p.columns = columns;
        p.row_spacing_mm = row_spacing_mm;
        p.outline.shape = static_cast<PrepOutline::Shape>(i % 3);
        p.outline.a = 4.8 + 0.9 * std::fmod(0.37 * i, 1.0);
        p.outline.b = p.outline.shape == PrepOutline::Shape::Circle
                          ? p.outline.a
                          : p.outline.a - 0.3 - 0.1 * (i % 4);
        p.outline.corner_radius = 0.65 * std::min(p.outline.a, p.outline.b);
        p.side_top_mm = 4.2 + 0.1 * (i % 5);
        p.scallop_mm = 0.1 * (i % 4);
        if (i % 2 == 1) p.frame = y_up_tilted_frame(0.05 * (i % 5));
        if (perturbation) in.perturbation = perturbation(i);
        geo::StudyCase c;
        c.name = std::string(i % 3 == 0   ? "round"
                             : i % 3 == 1 ? "oval"
                                          : "box") +
                 "-" + std::to_string(i + 1);
        c.load = [in](const geo::Progress&) -> geo::Result<geo::StudyCaseData> {
            geo::StudyCaseData d;
            const auto prep = make_analytic_prep(in.params);
            d.original = prep.original;
            d.axis = prep.axis;
            d.designer_input = in;
            return d;
        };
        cases.push_back(std::move(c));
    }
    return cases;
}

/// The analytic designer: builds the preparation with the standard's values plus the case's
/// perturbation.
inline geo::DesignFunction analytic_designer() {
    return [](const geo::StudyCase&, const geo::StudyCaseData& data, const geo::DesignStandard& st,
              const geo::Progress&) -> geo::Result<geo::TriMesh> {
        const auto& in = std::any_cast<const AnalyticCaseInput&>(data.designer_input);
        AnalyticPrepParams p = in.params;
        p.occlusal_reduction_mm = *st.values.occlusal_reduction_mm + in.perturbation.occlusal_mm;
        p.shoulder_width_mm = *st.values.shoulder_width_mm + in.perturbation.width_mm;
        p.convergence_rad = *st.values.convergence_rad + in.perturbation.convergence_rad;
        return make_analytic_prep(p).prepared;
    };
}

}  // namespace crownprep::fixtures
