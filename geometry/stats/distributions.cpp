#include "geometry/stats/distributions.h"

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace crownprep::geo {
namespace {

// Exceptions never cross the geometry API: every Boost.Math error becomes errno + a NaN/inf
// return, which the checks below turn into an Error (the inputs are validated first anyway).
using NoThrow = boost::math::policies::policy<
    boost::math::policies::domain_error<boost::math::policies::errno_on_error>,
    boost::math::policies::pole_error<boost::math::policies::errno_on_error>,
    boost::math::policies::overflow_error<boost::math::policies::errno_on_error>,
    boost::math::policies::underflow_error<boost::math::policies::ignore_error>,
    boost::math::policies::evaluation_error<boost::math::policies::errno_on_error>,
    boost::math::policies::rounding_error<boost::math::policies::errno_on_error>>;

bool positive_df(double df) {
    return std::isfinite(df) && df > 0.0;
}

Result<double> checked(double p, const char* what) {
    if (!std::isfinite(p))
        return make_error(ErrorCode::SolverFailed,
                          std::string(what) + ": the tail probability did not evaluate");
    return std::clamp(p, 0.0, 1.0);
}

}  // namespace

Result<double> f_upper_tail(double f, double df1, double df2) {
    if (!positive_df(df1) || !positive_df(df2))
        return make_error(ErrorCode::InvalidInput,
                          "F distribution: degrees of freedom must be positive (got " +
                              std::to_string(df1) + ", " + std::to_string(df2) + ")");
    if (std::isnan(f))
        return make_error(ErrorCode::InvalidInput, "F distribution: the statistic is NaN");
    if (f <= 0.0) return 1.0;
    if (std::isinf(f)) return 0.0;
    const boost::math::fisher_f_distribution<double, NoThrow> dist(df1, df2);
    return checked(boost::math::cdf(boost::math::complement(dist, f)), "F distribution");
}

Result<double> t_two_tailed(double t, double df) {
    if (!positive_df(df))
        return make_error(
            ErrorCode::InvalidInput,
            "t distribution: degrees of freedom must be positive (got " + std::to_string(df) + ")");
    if (std::isnan(t))
        return make_error(ErrorCode::InvalidInput, "t distribution: the statistic is NaN");
    if (std::isinf(t)) return 0.0;
    const boost::math::students_t_distribution<double, NoThrow> dist(df);
    return checked(2.0 * boost::math::cdf(boost::math::complement(dist, std::abs(t))),
                   "t distribution");
}

}  // namespace crownprep::geo
