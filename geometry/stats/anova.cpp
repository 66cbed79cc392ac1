#include "geometry/stats/anova.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/stats/distributions.h"

namespace crownprep::geo {

Result<AnovaTable> one_way_anova(const std::vector<std::vector<double>>& groups) {
    if (groups.size() < 2)
        return make_error(ErrorCode::InvalidInput, "ANOVA: needs at least 2 groups (got " +
                                                       std::to_string(groups.size()) + ")");
    std::size_t n = 0;
    double sum = 0.0;
    for (std::size_t g = 0; g < groups.size(); ++g) {
        if (groups[g].empty())
            return make_error(ErrorCode::InvalidInput,
                              "ANOVA: group " + std::to_string(g) + " is empty");
        for (std::size_t j = 0; j < groups[g].size(); ++j) {
            if (!std::isfinite(groups[g][j]))
                return make_error(ErrorCode::InvalidInput, "ANOVA: value " + std::to_string(j) +
                                                               " of group " + std::to_string(g) +
                                                               " is not finite");
            sum += groups[g][j];
        }
        n += groups[g].size();
    }
    const std::size_t k = groups.size();
    if (n <= k)
        return make_error(ErrorCode::InvalidInput,
                          "ANOVA: " + std::to_string(n) + " values in " + std::to_string(k) +
                              " groups leave no within-group degrees of freedom");
    const double grand = sum / static_cast<double>(n);
    AnovaTable t;
    for (const auto& group : groups) {
        double m = 0.0;
        for (double v : group) m += v;
        m /= static_cast<double>(group.size());
        t.ss_between += static_cast<double>(group.size()) * (m - grand) * (m - grand);
        for (double v : group) {
            t.ss_within += (v - m) * (v - m);
            t.ss_total += (v - grand) * (v - grand);
        }
    }
    t.df_between = static_cast<int>(k) - 1;
    t.df_within = static_cast<int>(n - k);
    t.df_total = static_cast<int>(n) - 1;
    t.ms_between = t.ss_between / t.df_between;
    t.ms_within = t.ss_within / t.df_within;
    // A within-group spread below rounding level of the data counts as none (exactly repeated
    // values still leave ~1e-30 of cancellation noise).
    const double scale = std::max(t.ss_total, grand * grand * static_cast<double>(n));
    const bool no_within = t.ss_within <= 1e-28 * scale;
    const bool no_between = t.ss_between <= 1e-28 * scale;
    if (no_within && no_between) return t;  // F and p undefined (NaN)
    t.f = no_within ? std::numeric_limits<double>::infinity() : t.ms_between / t.ms_within;
    auto p = f_upper_tail(t.f, t.df_between, t.df_within);
    if (!p) return p.error();
    t.p = *p;
    return t;
}

}  // namespace crownprep::geo
