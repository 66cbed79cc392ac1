#include "geometry/stats/descriptive.h"

#include <algorithm>
#include <cmath>

namespace crownprep::geo {

Summary summarize(const std::vector<double>& values) {
    Summary s;
    double sum = 0.0;
    for (double v : values) {
        if (!std::isfinite(v)) continue;
        if (s.count == 0) s.min = s.max = v;
        s.min = std::min(s.min, v);
        s.max = std::max(s.max, v);
        sum += v;
        ++s.count;
    }
    if (s.count == 0) return s;
    s.mean = sum / static_cast<double>(s.count);
    double ss = 0.0;
    for (double v : values)
        if (std::isfinite(v)) ss += (v - s.mean) * (v - s.mean);
    s.sd = s.count > 1 ? std::sqrt(ss / static_cast<double>(s.count - 1)) : 0.0;
    return s;
}

std::vector<double> absolute_errors(const std::vector<double>& values, double reference) {
    std::vector<double> e;
    e.reserve(values.size());
    for (double v : values) e.push_back(std::abs(v - reference));
    return e;
}

}  // namespace crownprep::geo
