#pragma once
// Tail probabilities of the F and Student t distributions (Boost.Math underneath), for the
// p-values of the ANOVA, Levene's test and the t tests.

#include "geometry/core/result.h"

namespace crownprep::geo {

/// P(X > f) for X ~ F(df1, df2): the p-value of an F test ("Sig." in SPSS). Degrees of freedom
/// may be fractional. f = +inf gives 0; f ≤ 0 gives 1.
/// Errors: InvalidInput (df1 or df2 not finite and positive, f NaN).
[[nodiscard]] Result<double> f_upper_tail(double f, double df1, double df2);

/// P(|T| > |t|) for T ~ t(df): the two-tailed p-value of a t test. df may be fractional (Welch).
/// Errors: InvalidInput (df not finite and positive, t NaN).
[[nodiscard]] Result<double> t_two_tailed(double t, double df);

}  // namespace crownprep::geo
