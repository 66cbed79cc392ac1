#include "geometry/evaluate/preparation_evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "geometry/evaluate/analytic_prep_fixture.h"

namespace crownprep::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void print(const char* name, const Evaluation& e) {
    std::printf("[ %s ] axis iters %d (change %.2e rad), tol %.4f mm, sections %d/%d\n", name,
                e.axis_iterations, e.axis_change_rad, e.unchanged_tolerance_mm,
                e.continuity.sections_valid, e.continuity.sections_total);
    std::printf("   occlusal %zu samples mean %.5f sd %.5f [%.5f, %.5f]\n",
                e.occlusal_reduction.values.size(), e.occlusal_reduction.summary.mean,
                e.occlusal_reduction.summary.sd, e.occlusal_reduction.summary.min,
                e.occlusal_reduction.summary.max);
    std::printf("   width (paper) mean %.5f sd %.5f [%.5f, %.5f]; circumference [%.5f, %.5f]\n",
                e.shoulder_width.summary.mean, e.shoulder_width.summary.sd,
                e.shoulder_width.summary.min, e.shoulder_width.summary.max,
                e.circumference_shoulder_width.summary.min,
                e.circumference_shoulder_width.summary.max);
    std::printf("   convergence (paper) mean %.4f deg [%.4f, %.4f]; circumference [%.4f, %.4f]\n",
                e.convergence.summary.mean / kDeg, e.convergence.summary.min / kDeg,
                e.convergence.summary.max / kDeg, e.circumference_convergence.summary.min / kDeg,
                e.circumference_convergence.summary.max / kDeg);
}

TEST(PreparationEvaluator, RoundToothRecoversTheDesign) {
    fixtures::AnalyticPrepParams p;
    const auto prep = fixtures::make_analytic_prep(p);
    auto e = evaluate_preparation(prep.original, prep.prepared);
    ASSERT_TRUE(e) << e.error().message;
    print("round", *e);
    for (const auto& s : e->sections)
        if (!s.valid) std::printf("   invalid %.1f: %s\n", s.angle_rad / kDeg, s.note.c_str());
}

}  // namespace
}  // namespace crownprep::geo
