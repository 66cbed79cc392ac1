// Statistics against reference values. The references were computed once with R 4.2.2 (Debian
// r-base-core; R is not a project dependency), e.g.
//   2*pt(-1.471, 38); pf(0.644, 19, 20, lower.tail=FALSE); anova(lm(x ~ g));
//   anova(lm(abs(x - tapply(x, g, mean)[g]) ~ g))     # Levene, mean-centred
//   t.test(a, b, var.equal=TRUE); t.test(a, b, var.equal=FALSE)
// and are asserted to 4 significant figures (relative 5e-5) or better.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "geometry/stats/anova.h"
#include "geometry/stats/descriptive.h"
#include "geometry/stats/distributions.h"
#include "geometry/stats/levene.h"
#include "geometry/stats/t_test.h"

namespace crownprep::geo {
namespace {

// |got − want| within 5e-5 of |want|: four significant figures.
void expect_sig4(double got, double want) {
    EXPECT_NEAR(got, want, 5e-5 * std::abs(want)) << "want " << want;
}

TEST(StatsDistributions, PaperTablesPValues) {
    // The paper's own tables (Liang & Yuan, Tables 1, 2, 3, 4, 5, 6) and R's values for them.
    expect_sig4(*t_two_tailed(-1.471, 38), 0.1495242116);      // Table 2: "0.150"
    expect_sig4(*t_two_tailed(-1.471, 28.076), 0.1524112166);  // Table 2 Welch: "0.152"
    expect_sig4(*f_upper_tail(0.644, 19, 20), 0.8288143602);   // Table 1: "0.829"
    expect_sig4(*f_upper_tail(8.115, 1, 38), 0.007049124352);  // Table 2 Levene: "0.007"
    expect_sig4(*f_upper_tail(0.913, 19, 20), 0.5770412396);   // Table 3: "0.577"
    expect_sig4(*f_upper_tail(0.599, 19, 20), 0.8653245182);   // Table 5: "0.865"
    expect_sig4(*t_two_tailed(1.971, 38), 0.05603936476);      // Table 4: "0.056"
    expect_sig4(*t_two_tailed(1.971, 37.742), 0.05608980688);  // Table 4 Welch
    expect_sig4(*f_upper_tail(0.494, 1, 38), 0.486432234);     // Table 4 Levene: "0.486"
    // And the paper's rounding: the three digits it prints.
    EXPECT_NEAR(*t_two_tailed(-1.471, 38), 0.150, 0.0005);
    EXPECT_NEAR(*f_upper_tail(0.644, 19, 20), 0.829, 0.0005);
    EXPECT_NEAR(*f_upper_tail(8.115, 1, 38), 0.007, 0.0005);
}

TEST(StatsDistributions, FractionalAndExtremeDegreesOfFreedom) {
    expect_sig4(*t_two_tailed(3.5, 2.5), 0.05234554696);
    expect_sig4(*f_upper_tail(12.3, 3, 7.5), 0.002831710897);
    expect_sig4(*t_two_tailed(0.2, 1000), 0.8415212443);
    EXPECT_DOUBLE_EQ(*t_two_tailed(0.0, 10), 1.0);
    EXPECT_DOUBLE_EQ(*f_upper_tail(0.0, 2, 10), 1.0);
    EXPECT_DOUBLE_EQ(*f_upper_tail(std::numeric_limits<double>::infinity(), 2, 10), 0.0);
    EXPECT_DOUBLE_EQ(*t_two_tailed(-std::numeric_limits<double>::infinity(), 5), 0.0);
}

TEST(StatsDistributions, BadInputIsAnError) {
    EXPECT_EQ(f_upper_tail(1.0, 0, 5).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(f_upper_tail(1.0, 2, -1).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(f_upper_tail(std::nan(""), 2, 3).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(t_two_tailed(1.0, 0).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(t_two_tailed(1.0, std::numeric_limits<double>::infinity()).error().code,
              ErrorCode::InvalidInput);
    EXPECT_EQ(t_two_tailed(std::nan(""), 3).error().code, ErrorCode::InvalidInput);
}

TEST(StatsDescriptive, MeanSampleSdExtremes) {
    const Summary s = summarize({2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0});
    EXPECT_EQ(s.count, 8u);
    EXPECT_DOUBLE_EQ(s.mean, 5.0);
    EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), 1e-14);  // divisor n − 1
    EXPECT_EQ(s.min, 2.0);
    EXPECT_EQ(s.max, 9.0);
    // Two-pass: a large offset does not cancel the spread.
    const Summary big = summarize({1e9 + 1, 1e9 + 2, 1e9 + 3});
    EXPECT_NEAR(big.sd, 1.0, 1e-6);
    EXPECT_EQ(summarize({3.5}).sd, 0.0);
    const Summary none = summarize({});
    EXPECT_EQ(none.count, 0u);
    EXPECT_TRUE(std::isnan(none.mean));
    EXPECT_EQ(summarize({1.0, std::nan(""), 3.0}).count, 2u);
    const auto e = absolute_errors({0.9, 1.2}, 1.0);
    EXPECT_NEAR(e[0], 0.1, 1e-15);
    EXPECT_NEAR(e[1], 0.2, 1e-15);
}

const std::vector<std::vector<double>> kGroups = {
    {2.1, 2.5, 1.9, 2.8, 2.2}, {3.1, 2.9, 3.5, 3.3}, {1.2, 1.8, 1.5, 1.1, 1.6, 1.4}};

TEST(StatsAnova, MatchesR) {
    auto a = one_way_anova(kGroups);
    ASSERT_TRUE(a) << a.error().message;
    expect_sig4(a->ss_between, 7.576);
    expect_sig4(a->ss_within, 1.033333333);
    expect_sig4(a->ss_total, 7.576 + 1.033333333);
    EXPECT_EQ(a->df_between, 2);
    EXPECT_EQ(a->df_within, 12);
    EXPECT_EQ(a->df_total, 14);
    expect_sig4(a->ms_between, 3.788);
    expect_sig4(a->ms_within, 0.08611111111);
    expect_sig4(a->f, 43.98967742);
    expect_sig4(a->p, 2.989685441e-06);
}

TEST(StatsAnova, DegenerateAndBadInput) {
    EXPECT_EQ(one_way_anova({{1.0, 2.0}}).error().code, ErrorCode::InvalidInput);  // one group
    EXPECT_EQ(one_way_anova({{1.0, 2.0}, {}}).error().code,
              ErrorCode::InvalidInput);                                              // empty group
    EXPECT_EQ(one_way_anova({{1.0}, {2.0}}).error().code, ErrorCode::InvalidInput);  // N == k
    EXPECT_EQ(one_way_anova({{1.0, NAN}, {2.0, 3.0}}).error().code, ErrorCode::InvalidInput);
    // Nothing varies: F and p undefined, no crash.
    auto same = one_way_anova({{1.0, 1.0}, {1.0, 1.0}});
    ASSERT_TRUE(same);
    EXPECT_TRUE(std::isnan(same->f));
    EXPECT_TRUE(std::isnan(same->p));
    // Only the groups differ: F infinite, p 0.
    auto apart = one_way_anova({{1.0, 1.0}, {2.0, 2.0}});
    ASSERT_TRUE(apart);
    EXPECT_TRUE(std::isinf(apart->f));
    EXPECT_EQ(apart->p, 0.0);
}

TEST(StatsLevene, MatchesRMeanCentred) {
    auto l = levene_test(kGroups);
    ASSERT_TRUE(l) << l.error().message;
    expect_sig4(l->f, 0.5303867403);
    EXPECT_EQ(l->df1, 2);
    EXPECT_EQ(l->df2, 12);
    expect_sig4(l->p, 0.6015532704);
}

TEST(StatsTTest, PooledAndWelchMatchR) {
    const std::vector<double> a = {0.012, 0.008, 0.015, 0.011, 0.009, 0.020, 0.007};
    const std::vector<double> b = {0.004, 0.006, 0.005, 0.003, 0.007, 0.005, 0.004, 0.006};
    auto r = independent_t_test(a, b);
    ASSERT_TRUE(r) << r.error().message;
    expect_sig4(r->equal_variances.t, 4.019432404);
    EXPECT_DOUBLE_EQ(r->equal_variances.df, 13.0);
    expect_sig4(r->equal_variances.p, 0.001457776974);
    expect_sig4(r->equal_variances.mean_difference, 0.006714285714);
    expect_sig4(r->equal_variances.se_difference, 0.001670456184);
    expect_sig4(r->unequal_variances.t, 3.781234538);
    expect_sig4(r->unequal_variances.df, 6.875567077);
    expect_sig4(r->unequal_variances.p, 0.007114024298);
    expect_sig4(r->unequal_variances.se_difference, 0.001775686128);
    expect_sig4(r->levene.f, 5.876077266);
    EXPECT_EQ(r->levene.df1, 1);
    EXPECT_EQ(r->levene.df2, 13);
    expect_sig4(r->levene.p, 0.03067062744);
}

TEST(StatsTTest, SignAndEqualSizesShareTheStandardError) {
    // With n1 == n2 the pooled and Welch standard errors coincide (as in the paper's tables).
    const std::vector<double> a = {1.0, 2.0, 3.0, 4.0}, b = {2.0, 4.0, 6.0, 9.0};
    auto r = independent_t_test(a, b);
    ASSERT_TRUE(r);
    EXPECT_LT(r->equal_variances.t, 0.0);
    EXPECT_NEAR(r->equal_variances.se_difference, r->unequal_variances.se_difference, 1e-15);
    EXPECT_NEAR(r->equal_variances.t, r->unequal_variances.t, 1e-14);
    EXPECT_LT(r->unequal_variances.df, 6.0);
}

TEST(StatsTTest, DegenerateAndBadInput) {
    EXPECT_EQ(independent_t_test({1.0}, {1.0, 2.0}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(independent_t_test({1.0, 2.0}, {INFINITY, 2.0}).error().code,
              ErrorCode::InvalidInput);
    auto flat = independent_t_test({1.0, 1.0, 1.0}, {1.0, 1.0});
    ASSERT_TRUE(flat);
    EXPECT_TRUE(std::isnan(flat->equal_variances.t));
    EXPECT_TRUE(std::isnan(flat->levene.f));
    auto apart = independent_t_test({1.0, 1.0}, {2.0, 2.0});
    ASSERT_TRUE(apart);
    EXPECT_TRUE(std::isinf(apart->equal_variances.t));
    EXPECT_EQ(apart->equal_variances.p, 0.0);
}

}  // namespace
}  // namespace crownprep::geo
