#pragma once
// Descriptive statistics of a sample: count, mean, sample standard deviation, extremes.

#include <cstddef>
#include <limits>
#include <vector>

namespace crownprep::geo {

/// The summary the paper's tables report for a sample ("mean ± sd, min, max").
struct Summary {
    std::size_t count = 0;
    double mean = std::numeric_limits<double>::quiet_NaN();
    /// Sample standard deviation (divisor n − 1, as SPSS and R report it); 0 for one value.
    double sd = std::numeric_limits<double>::quiet_NaN();
    double min = std::numeric_limits<double>::quiet_NaN();
    double max = std::numeric_limits<double>::quiet_NaN();

    bool empty() const { return count == 0; }
};

/// Mean, sample sd (two-pass, so large offsets do not cancel), min and max of `values`.
/// An empty sample gives count 0 and NaN everywhere; non-finite values are skipped (they are
/// counted nowhere), so a caller that needs them all finite checks `count == values.size()`.
Summary summarize(const std::vector<double>& values);

/// |values[i] − reference| for every value (the absolute errors against a design value).
std::vector<double> absolute_errors(const std::vector<double>& values, double reference);

}  // namespace crownprep::geo
