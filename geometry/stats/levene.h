#pragma once
// Levene's test for the equality of group variances, in the mean-centred form SPSS reports
// beside the independent-samples t test (the paper's Tables 2, 4 and 6).

#include <limits>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

struct LeveneTest {
    double f = std::numeric_limits<double>::quiet_NaN();  ///< NaN when every |deviation| is equal
    int df1 = 0;                                          ///< k − 1
    int df2 = 0;                                          ///< N − k
    double p = std::numeric_limits<double>::quiet_NaN();  ///< P(F(df1, df2) > f)
};

/// Levene (1960) with the group means: the one-way ANOVA F of z_ij = |x_ij − mean_i|.
/// (The Brown–Forsythe variant would centre on the medians; SPSS's t-test table uses the means.)
/// Errors: as one_way_anova (InvalidInput).
[[nodiscard]] Result<LeveneTest> levene_test(const std::vector<std::vector<double>>& groups);

}  // namespace crownprep::geo
