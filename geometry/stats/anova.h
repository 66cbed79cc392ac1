#pragma once
// One-way analysis of variance (the paper's Tables 1, 3 and 5: errors across tooth morphologies).

#include <limits>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

/// The ANOVA table as SPSS prints it.
struct AnovaTable {
    double ss_between = 0.0;  ///< Σ_i n_i (mean_i − grand mean)²
    double ss_within = 0.0;   ///< Σ_i Σ_j (x_ij − mean_i)²
    double ss_total = 0.0;    ///< Σ (x − grand mean)² = between + within
    int df_between = 0;       ///< k − 1
    int df_within = 0;        ///< N − k
    int df_total = 0;         ///< N − 1
    double ms_between = 0.0;  ///< ss_between / df_between
    double ms_within = 0.0;   ///< ss_within / df_within
    /// ms_between / ms_within; +inf when only the groups differ (ms_within 0), NaN when nothing
    /// varies at all (then p is NaN too).
    double f = std::numeric_limits<double>::quiet_NaN();
    double p = std::numeric_limits<double>::quiet_NaN();  ///< P(F(df_between, df_within) > f)
};

/// One-way ANOVA of k groups (each a sample, sizes may differ) under the usual fixed-effects model.
/// \pre k ≥ 2, every group non-empty, N > k, all values finite.
/// Errors: InvalidInput (fewer than 2 groups, an empty group, no within-group degrees of freedom,
/// a non-finite value, naming the group and index).
[[nodiscard]] Result<AnovaTable> one_way_anova(const std::vector<std::vector<double>>& groups);

}  // namespace crownprep::geo
