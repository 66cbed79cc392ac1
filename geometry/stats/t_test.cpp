#include "geometry/stats/t_test.h"

#include <cmath>
#include <string>

#include "geometry/stats/descriptive.h"
#include "geometry/stats/distributions.h"

namespace crownprep::geo {
namespace {

// t = d / se with its two-tailed p; a zero standard error gives NaN (d = 0) or ±inf (p = 0).
Result<void> fill(TTestRow& row, double df) {
    row.df = df;
    if (row.se_difference > 0.0) {
        row.t = row.mean_difference / row.se_difference;
    } else if (row.mean_difference != 0.0) {
        row.t = std::copysign(std::numeric_limits<double>::infinity(), row.mean_difference);
    } else {
        return {};  // t and p stay NaN
    }
    if (!(df > 0.0) || !std::isfinite(df)) return {};
    auto p = t_two_tailed(row.t, df);
    if (!p) return p.error();
    row.p = *p;
    return {};
}

}  // namespace

Result<IndependentTTest> independent_t_test(const std::vector<double>& a,
                                            const std::vector<double>& b) {
    const std::vector<double>* samples[2] = {&a, &b};
    for (int s = 0; s < 2; ++s) {
        if (samples[s]->size() < 2)
            return make_error(ErrorCode::InvalidInput,
                              std::string("t test: sample ") + (s == 0 ? "a" : "b") +
                                  " needs at least 2 values (got " +
                                  std::to_string(samples[s]->size()) + ")");
        for (std::size_t i = 0; i < samples[s]->size(); ++i)
            if (!std::isfinite((*samples[s])[i]))
                return make_error(ErrorCode::InvalidInput,
                                  std::string("t test: value ") + std::to_string(i) +
                                      " of sample " + (s == 0 ? "a" : "b") + " is not finite");
    }
    IndependentTTest r;
    auto levene = levene_test({a, b});
    if (!levene) return levene.error();
    r.levene = *levene;

    const Summary sa = summarize(a), sb = summarize(b);
    const double n1 = static_cast<double>(a.size()), n2 = static_cast<double>(b.size());
    const double v1 = sa.sd * sa.sd, v2 = sb.sd * sb.sd;
    const double d = sa.mean - sb.mean;

    // Pooled: sp² = ((n1−1)s1² + (n2−1)s2²) / (n1+n2−2), se = sp·sqrt(1/n1 + 1/n2).
    const double sp2 = ((n1 - 1.0) * v1 + (n2 - 1.0) * v2) / (n1 + n2 - 2.0);
    r.equal_variances.mean_difference = d;
    r.equal_variances.se_difference = std::sqrt(sp2 * (1.0 / n1 + 1.0 / n2));
    if (auto ok = fill(r.equal_variances, n1 + n2 - 2.0); !ok) return ok.error();

    // Welch: se² = s1²/n1 + s2²/n2, df = se⁴ / ((s1²/n1)²/(n1−1) + (s2²/n2)²/(n2−1)).
    const double q1 = v1 / n1, q2 = v2 / n2;
    r.unequal_variances.mean_difference = d;
    r.unequal_variances.se_difference = std::sqrt(q1 + q2);
    const double denom = q1 * q1 / (n1 - 1.0) + q2 * q2 / (n2 - 1.0);
    const double welch_df = denom > 0.0 ? (q1 + q2) * (q1 + q2) / denom : n1 + n2 - 2.0;
    if (auto ok = fill(r.unequal_variances, welch_df); !ok) return ok.error();
    return r;
}

}  // namespace crownprep::geo
