#include "geometry/registration/align_landmarks.h"

#include <gtest/gtest.h>

#include "geometry/registration/registration_test_shapes.h"

namespace geo = crownprep::geo;
using Eigen::Vector3d;

namespace {

std::vector<Vector3d> picks() {  // four cusp-tip-like, non-coplanar points (mm)
    return {
        {3.1, 2.4, 7.0}, {-2.9, 2.2, 6.6}, {3.0, -2.5, 6.8}, {-3.2, -2.6, 6.1}, {0.2, 0.1, 5.0}};
}

Eigen::Isometry3d some_motion() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.7, Vector3d(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
    T.translation() = Vector3d(12.0, -4.5, 30.25);
    return T;
}

}  // namespace

TEST(AlignLandmarks, RecoversExactRigidMotion) {
    for (std::size_t n : {3u, 4u, 5u}) {
        std::vector<Vector3d> m = picks(), f;
        m.resize(n);
        const Eigen::Isometry3d T = some_motion();
        for (const auto& p : m) f.push_back(T * p);
        geo::LandmarkReport rep;
        auto r = geo::align_landmarks(m, f, &rep);
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_LT((r->matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9) << n;
        EXPECT_LT(rep.rms_mm, 1e-9);
        EXPECT_EQ(rep.residuals_mm.size(), n);
        EXPECT_NEAR(r->linear().determinant(), 1.0, 1e-12);
    }
}

TEST(AlignLandmarks, NoisyPicksGiveTheLeastSquaresAnswer) {
    const std::vector<Vector3d> m = picks();
    const Eigen::Isometry3d T = some_motion();
    const std::vector<Vector3d> noise = {
        {0.3, -0.2, 0.1}, {-0.1, 0.4, -0.3}, {0.2, 0.2, 0.2}, {-0.4, 0.0, 0.1}, {0.0, -0.3, 0.25}};
    std::vector<Vector3d> f;
    for (std::size_t i = 0; i < m.size(); ++i) f.push_back(T * m[i] + noise[i]);
    geo::LandmarkReport rep;
    auto r = geo::align_landmarks(m, f, &rep);
    ASSERT_TRUE(r) << r.error().message;
    // Optimality: the residuals sum to zero (translation) and sum (R m_i') x f_i' = 0 (rotation).
    Vector3d cm = Vector3d::Zero(), cf = Vector3d::Zero(), rs = Vector3d::Zero(),
             torque = Vector3d::Zero();
    for (std::size_t i = 0; i < m.size(); ++i) {
        cm += m[i];
        cf += f[i];
        rs += *r * m[i] - f[i];
    }
    cm /= 5.0;
    cf /= 5.0;
    for (std::size_t i = 0; i < m.size(); ++i)
        torque += (r->linear() * (m[i] - cm)).cross(f[i] - cf);
    EXPECT_LT(rs.norm(), 1e-9);
    EXPECT_LT(torque.norm(), 1e-9);
    // and it beats small perturbations of itself
    auto cost = [&](const Eigen::Isometry3d& X) {
        double s = 0;
        for (std::size_t i = 0; i < m.size(); ++i) s += (X * m[i] - f[i]).squaredNorm();
        return s;
    };
    const double best = cost(*r);
    for (int k = 0; k < 6; ++k) {
        Eigen::Isometry3d P = *r;
        if (k < 3)
            P.prerotate(Eigen::AngleAxisd(1e-3, Vector3d::Unit(k)));
        else
            P.pretranslate(1e-3 * Vector3d::Unit(k - 3));
        EXPECT_GT(cost(P), best);
    }
    double ss = 0;
    for (double e : rep.residuals_mm) ss += e * e;
    EXPECT_NEAR(rep.rms_mm, std::sqrt(ss / 5.0), 1e-12);
    EXPECT_NEAR(rep.rms_mm * rep.rms_mm * 5.0, best, 1e-9);
}

TEST(AlignLandmarks, TooFewOrMismatched) {
    std::vector<Vector3d> m = picks();
    auto r = geo::align_landmarks({m[0], m[1]}, {m[0], m[1]});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("at least 3"), std::string::npos) << r.error().message;
    r = geo::align_landmarks({m[0], m[1], m[2], m[3]}, {m[0], m[1], m[2]});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("moving has 4 points but fixed has 3"), std::string::npos)
        << r.error().message;
    r = geo::align_landmarks({}, {});
    ASSERT_FALSE(r);
}

TEST(AlignLandmarks, DuplicatedPickIsNamed) {
    std::vector<Vector3d> m = picks(), f = picks();
    m.resize(4);
    f.resize(4);
    m[2] = m[0] + Vector3d(0.01, 0, 0);
    auto r = geo::align_landmarks(m, f);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("moving point 3 duplicates point 1"), std::string::npos)
        << r.error().message;
    m = picks();
    m.resize(4);
    f[3] = f[1];
    r = geo::align_landmarks(m, f);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("fixed point 4 duplicates point 2"), std::string::npos)
        << r.error().message;
}

TEST(AlignLandmarks, CollinearPicksAreRejected) {
    std::vector<Vector3d> m = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2.001}, {3.5, 3.5, 3.5}};
    auto r = geo::align_landmarks(m, m);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("nearly collinear; pick a point away from the line"),
              std::string::npos)
        << r.error().message;
}

// A disagreeing pair is not refused any more (issue 9: ICP converges from picks 1-1.5 mm off):
// it is aligned, and the report's warning names it.
TEST(AlignLandmarks, DisagreeingPairIsAlignedAndNamed) {
    std::vector<Vector3d> m = picks(), f;
    m.resize(4);
    const Eigen::Isometry3d T = some_motion();
    for (const auto& p : m) f.push_back(T * p);
    f[1] += T.linear() * Vector3d(0.0, -4.0, 0.0);  // pair 2 picked on the wrong cusp
    geo::LandmarkReport rep;
    auto r = geo::align_landmarks(m, f, &rep);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(r->linear().determinant(), 1.0, 1e-12);
    EXPECT_EQ(rep.inconsistent_pair, 1);
    EXPECT_GT(rep.max_distance_mismatch_mm, 1.5);
    ASSERT_EQ(rep.warnings.size(), 1u);
    EXPECT_NE(rep.warnings[0].find("pair 2 disagrees: distance to pair "), std::string::npos)
        << rep.warnings[0];
    EXPECT_NE(rep.warnings[0].find("on moving"), std::string::npos);
    EXPECT_NE(rep.warnings[0].find("pick pair 2 again"), std::string::npos);
    // It is still the least-squares fit: the residuals sum to zero.
    Vector3d rs = Vector3d::Zero();
    for (std::size_t i = 0; i < m.size(); ++i) rs += *r * m[i] - f[i];
    EXPECT_LT(rs.norm(), 1e-9);
    // a 0.5 mm pick error is no warning
    f[1] = T * m[1] + Vector3d(0.3, 0.3, -0.2);
    ASSERT_TRUE(geo::align_landmarks(m, f, &rep));
    EXPECT_TRUE(rep.warnings.empty());
    EXPECT_EQ(rep.inconsistent_pair, -1);
}

// The case: four pairs each about 1 mm off (distance mismatches up to ~2.5 mm) align.
TEST(AlignLandmarks, SloppyPicksAlignWithAWarning) {
    std::vector<Vector3d> m = picks(), f;
    m.resize(4);
    const Eigen::Isometry3d T = some_motion();
    const Vector3d off[4] = {
        {0.9, -0.4, 0.2}, {-0.7, 0.6, -0.3}, {0.2, 0.9, 0.5}, {-0.6, -0.7, 0.4}};
    for (std::size_t i = 0; i < 4; ++i) f.push_back(T * m[i] + off[i]);
    geo::LandmarkReport rep;
    auto r = geo::align_landmarks(m, f, &rep, {.max_distance_mismatch_mm = 1.0});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GE(rep.inconsistent_pair, 0);
    EXPECT_EQ(rep.warnings.size(), 1u);
    EXPECT_LT(rep.rms_mm, 1.2);
}

TEST(AlignLandmarks, NonFiniteIsInvalid) {
    std::vector<Vector3d> m = picks();
    m[1].x() = std::nan("");
    auto r = geo::align_landmarks(m, picks());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
}
