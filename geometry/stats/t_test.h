#pragma once
// The independent-samples t test as SPSS tabulates it (the paper's Tables 2, 4 and 6): Levene's
// test, then the t test with equal variances assumed (pooled) and not assumed (Welch).

#include <limits>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/stats/levene.h"

namespace crownprep::geo {

/// One row of the t-test table.
struct TTestRow {
    double t = std::numeric_limits<double>::quiet_NaN();
    double df = 0.0;  ///< n1 + n2 − 2 (pooled) or the Welch–Satterthwaite value (fractional)
    double p = std::numeric_limits<double>::quiet_NaN();  ///< two-tailed
    double mean_difference = 0.0;                         ///< mean(a) − mean(b)
    double se_difference = 0.0;                           ///< standard error of the difference
};

struct IndependentTTest {
    LeveneTest levene;
    TTestRow equal_variances;    ///< pooled variance
    TTestRow unequal_variances;  ///< Welch–Satterthwaite
};

/// Compares the means of two independent samples. When both standard errors are 0, t is NaN
/// (equal means) or ±inf, and p is NaN or 0; Levene's F is NaN when nothing varies.
/// \pre each sample has ≥ 2 values, all finite.
/// Errors: InvalidInput (a sample with fewer than 2 values, a non-finite value).
[[nodiscard]] Result<IndependentTTest> independent_t_test(const std::vector<double>& a,
                                                          const std::vector<double>& b);

}  // namespace crownprep::geo
