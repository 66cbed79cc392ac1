#include "geometry/stats/levene.h"

#include <cmath>

#include "geometry/stats/anova.h"

namespace crownprep::geo {

Result<LeveneTest> levene_test(const std::vector<std::vector<double>>& groups) {
    std::vector<std::vector<double>> deviations;
    deviations.reserve(groups.size());
    for (const auto& g : groups) {
        double m = 0.0;
        for (double v : g) m += v;
        if (!g.empty()) m /= static_cast<double>(g.size());
        std::vector<double> z;
        z.reserve(g.size());
        for (double v : g) z.push_back(std::abs(v - m));
        deviations.push_back(std::move(z));
    }
    auto a = one_way_anova(deviations);
    if (!a) return Error{a.error().code, "Levene's test: " + a.error().message};
    LeveneTest t;
    t.f = a->f;
    t.df1 = a->df_between;
    t.df2 = a->df_within;
    t.p = a->p;
    return t;
}

}  // namespace crownprep::geo
