// The whole CT→scan registration (issue 9): the CT tooth (closed, CT frame) onto the WHOLE sample
// scan (crown + gingiva + neighbours), from sloppy picks and without picks.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>

#include "geometry/registration/register_ct_to_scan.h"
#include "geometry/registration/registration_test_shapes.h"
#include "geometry/sample/molar.h"
#include "geometry/sample/molar_random.h"
#include "geometry/sample/sample_frames.h"

namespace geo = crownprep::geo;
namespace ts = crownprep::testshapes;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

struct Case {
    geo::MolarAnatomy anatomy;
    geo::TriMesh scan;      // the whole scan, scan frame
    geo::TriMesh ct_tooth;  // the true tooth in the CT frame
    Isometry3d truth;       // CT → scan
};

double secs_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Generated once per seed (make_molar + make_scan cost ~2 s).
const Case& sample(std::uint64_t seed) {
    static std::map<std::uint64_t, Case> cache;
    auto it = cache.find(seed);
    if (it != cache.end()) return it->second;
    Case c;
    auto a = geo::make_molar(geo::molar_params_from_seed(seed));
    EXPECT_TRUE(a) << a.error().message;
    c.anatomy = std::move(*a);
    auto scan = geo::make_scan(c.anatomy, {});
    EXPECT_TRUE(scan) << scan.error().message;
    c.scan = std::move(*scan);
    c.truth = geo::sample_ct_to_scan(seed);
    c.ct_tooth = ts::transformed(c.anatomy.tooth, c.truth.inverse());
    return cache.emplace(seed, std::move(c)).first->second;
}

struct Errors {
    double rot_deg = 0.0;
    double disp_mm = 0.0;  // largest displacement of the four landmarks (cusp tips, fossa)
};

Errors errors(const Isometry3d& est, const Case& c) {
    Errors e;
    e.rot_deg = ts::rotation_error_deg(est, c.truth);
    for (const Vector3d& p : c.anatomy.landmarks) {
        const Vector3d q = c.truth.inverse() * p;
        e.disp_mm = std::max(e.disp_mm, (est * q - p).norm());
    }
    return e;
}

// The picks: the four landmarks, CT side moved by `offsets` (CT frame, mm).
void picks(const Case& c, const std::vector<Vector3d>& offsets, std::vector<Vector3d>& ct,
           std::vector<Vector3d>& scan) {
    ct.clear();
    scan.clear();
    for (std::size_t i = 0; i < 4; ++i) {
        scan.push_back(c.anatomy.landmarks[i]);
        ct.push_back(c.truth.inverse() * c.anatomy.landmarks[i] + offsets[i]);
    }
}

}  // namespace

// The case: seed 5, four pairs each about 1 mm off.
TEST(RegisterCtToScan, SloppyPicksOnSeed5MeetTheTargets) {
    const Case& c = sample(5);
    std::vector<Vector3d> ct, scan;
    picks(c, {{0.8, -0.5, 0.3}, {-0.6, 0.7, -0.3}, {0.3, 0.8, 0.5}, {-0.7, -0.6, 0.4}}, ct, scan);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = geo::register_ct_to_scan(c.ct_tooth, c.scan, ct, scan);
    ASSERT_TRUE(r) << r.error().message;
    const Errors e0 = errors(r->initial, c);
    const Errors e = errors(r->ct_to_scan, c);
    std::printf(
        "[ register ] seed 5, picks ~1 mm off: landmarks %.2f deg / %.2f mm -> %.4f deg / %.4f mm; "
        "rms %.4f mm, offset %+.4f mm, %d iterations in %zu rounds, score %.2f, %.2f s\n",
        e0.rot_deg, e0.disp_mm, e.rot_deg, e.disp_mm, r->rms_mm, r->normal_offset_mm, r->iterations,
        r->rounds.size(), r->score, secs_since(t0));
    EXPECT_GT(e0.rot_deg, 1.0);  // the start really is sloppy
    EXPECT_LT(e.rot_deg, 0.05);
    EXPECT_LT(e.disp_mm, 0.02);
    EXPECT_TRUE(r->converged);
    EXPECT_LT(r->rms_mm, 0.03);  // scanner noise 0.01 mm
    EXPECT_LT(std::abs(r->normal_offset_mm), 0.01);
    EXPECT_GE(r->score, geo::kLowRegistrationScore);
    EXPECT_EQ(r->landmarks.rms_mm > 0.0, true);
    // The replay: the landmark placement, the coarse start, then one placement per ICP step,
    // ending at the result.
    ASSERT_EQ(r->history.size(), static_cast<std::size_t>(r->iterations) + 2);
    EXPECT_TRUE(r->history.front().isApprox(r->initial));
    EXPECT_TRUE(r->history.back().isApprox(r->ct_to_scan, 1e-9));
}

// Random pick errors up to 1.5 mm on every CT pick, several seeds.
TEST(RegisterCtToScan, PicksUpTo1p5MmOffOverSeeds) {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double worst_rot = 0.0, worst_disp = 0.0, worst_start = 0.0;
    int runs = 0;
    for (std::uint64_t seed : {2u, 9u}) {
        const Case& c = sample(seed);
        auto reg = geo::CtToScanRegistrar::create(c.ct_tooth, c.scan);
        ASSERT_TRUE(reg) << reg.error().message;
        for (int trial = 0; trial < 2; ++trial) {
            std::vector<Vector3d> off;
            for (int i = 0; i < 4; ++i) {
                Vector3d v;
                do v = Vector3d(u(rng), u(rng), u(rng));
                while (v.norm() > 1.0 || v.norm() < 0.3);
                off.push_back(1.5 * v);
            }
            std::vector<Vector3d> ct, scan;
            picks(c, off, ct, scan);
            auto r = reg->from_picks(ct, scan);
            ASSERT_TRUE(r) << "seed " << seed << " trial " << trial << ": " << r.error().message;
            const Errors e0 = errors(r->initial, c), e = errors(r->ct_to_scan, c);
            worst_start = std::max(worst_start, e0.rot_deg);
            worst_rot = std::max(worst_rot, e.rot_deg);
            worst_disp = std::max(worst_disp, e.disp_mm);
            ++runs;
            EXPECT_LT(e.rot_deg, 0.05) << "seed " << seed << " trial " << trial;
            EXPECT_LT(e.disp_mm, 0.02) << "seed " << seed << " trial " << trial;
        }
    }
    std::printf(
        "[ register ] %d runs, picks up to 1.5 mm off (start up to %.1f deg): worst %.4f "
        "deg / %.4f mm\n",
        runs, worst_start, worst_rot, worst_disp);
}

TEST(RegisterCtToScan, InconsistentPicksWarnButAlign) {
    const Case& c = sample(5);
    std::vector<Vector3d> ct, scan;
    picks(c, {{1.4, 0.0, 0.3}, {0.0, -1.3, 0.0}, {0.2, 0.2, 0.2}, {-0.3, 0.3, 0.0}}, ct, scan);
    auto r = geo::register_ct_to_scan(c.ct_tooth, c.scan, ct, scan);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GE(r->landmarks.inconsistent_pair, 0);
    ASSERT_FALSE(r->warnings.empty());
    EXPECT_NE(r->warnings.front().find("disagrees"), std::string::npos) << r->warnings.front();
    const Errors e = errors(r->ct_to_scan, c);
    EXPECT_LT(e.rot_deg, 0.05);
    EXPECT_LT(e.disp_mm, 0.02);
}

TEST(RegisterCtToScan, BadInputIsAnError) {
    const Case& c = sample(5);
    geo::TriMesh empty;
    auto e1 = geo::CtToScanRegistrar::create(empty, c.scan);
    ASSERT_FALSE(e1);
    EXPECT_EQ(e1.error().code, geo::ErrorCode::InvalidInput);
    auto reg = geo::CtToScanRegistrar::create(c.ct_tooth, c.scan);
    ASSERT_TRUE(reg);
    // Degenerate picks: refused as align_landmarks does.
    std::vector<Vector3d> two = {Vector3d::Zero(), Vector3d::UnitX()};
    auto e2 = reg->from_picks(two, two);
    ASSERT_FALSE(e2);
    EXPECT_EQ(e2.error().code, geo::ErrorCode::InvalidInput);
    // A placement far off the scan: nothing to crop.
    Isometry3d far = c.truth;
    far.pretranslate(Vector3d(80.0, 0.0, 0.0));
    auto e3 = reg->refine(far);
    ASSERT_FALSE(e3);
    EXPECT_EQ(e3.error().code, geo::ErrorCode::NotFound);
    Isometry3d nan = Isometry3d::Identity();
    nan.translation().x() = std::nan("");
    auto e4 = reg->refine(nan);
    ASSERT_FALSE(e4);
    EXPECT_EQ(e4.error().code, geo::ErrorCode::InvalidInput);
    geo::CtScanRefineOptions bad;
    bad.crop_radii_mm = {};
    auto e5 = reg->refine(c.truth, bad);
    ASSERT_FALSE(e5);
    EXPECT_EQ(e5.error().code, geo::ErrorCode::InvalidInput);
}

// No picks: the CT tooth in the sample's CT frame, and moved by a random rigid motion.
TEST(RegisterCtToScan, AutomaticOnSeed5) {
    const Case& c = sample(5);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = geo::register_ct_to_scan_auto(c.ct_tooth, c.scan);
    ASSERT_TRUE(r) << r.error().message;
    const Errors e = errors(r->ct_to_scan, c);
    std::printf(
        "[ register ] automatic, seed 5: %.4f deg / %.4f mm, %d starts, score %.2f vs "
        "%.2f, inliers %.2f, confident %d, %.2f s\n",
        e.rot_deg, e.disp_mm, r->search.candidates, r->search.best_score, r->search.runner_up_score,
        r->search.inliers, r->search.confident ? 1 : 0, secs_since(t0));
    EXPECT_LT(e.rot_deg, 0.05);
    EXPECT_LT(e.disp_mm, 0.02);
    EXPECT_TRUE(r->search.confident);
    EXPECT_GE(r->score, geo::kLowRegistrationScore);
}

// The convergence rate over 20 seeds x random CT frames (any rotation, up to 100 mm away; slow:
// run with --gtest_also_run_disabled_tests, CROWNPREP_AUTO_POSES=N poses per seed, default 2).
// Measured (1 pose per seed, 2 shared cores): 20/20 within 0.05 deg / 0.02 mm (worst 0.014 deg /
// 0.0014 mm), all confident (best start 0.76-0.87 of the crown on the scan against 0.19-0.31 for
// another basin), 9.4 s per run.
TEST(RegisterCtToScan, DISABLED_AutomaticSweep) {
    const int poses =
        std::getenv("CROWNPREP_AUTO_POSES") ? std::atoi(std::getenv("CROWNPREP_AUTO_POSES")) : 2;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int runs = 0, ok = 0, confident = 0, confident_wrong = 0;
    double total_s = 0.0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
        Case c;
        {
            auto a = geo::make_molar(geo::molar_params_from_seed(seed));
            ASSERT_TRUE(a);
            c.anatomy = std::move(*a);
            auto scan = geo::make_scan(c.anatomy, {});
            ASSERT_TRUE(scan);
            c.scan = std::move(*scan);
        }
        for (int k = 0; k < poses; ++k) {
            // A random CT frame: any rotation, a translation up to 100 mm.
            const Eigen::Quaterniond q =
                Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
            Isometry3d scan_to_ct = Isometry3d::Identity();
            scan_to_ct.linear() = q.toRotationMatrix();
            scan_to_ct.translation() = 100.0 * Vector3d(u(rng), u(rng), u(rng));
            c.truth = scan_to_ct.inverse();
            c.ct_tooth = ts::transformed(c.anatomy.tooth, scan_to_ct);
            const auto t0 = std::chrono::steady_clock::now();
            auto r = geo::register_ct_to_scan_auto(c.ct_tooth, c.scan);
            total_s += secs_since(t0);
            ++runs;
            if (!r) {
                std::printf("[ sweep ] seed %d pose %d: %s\n", int(seed), k,
                            r.error().message.c_str());
                continue;
            }
            const Errors e = errors(r->ct_to_scan, c);
            const bool good = e.rot_deg < 0.05 && e.disp_mm < 0.02;
            ok += good;
            confident += r->search.confident;
            confident_wrong += r->search.confident && !good;
            std::printf(
                "[ sweep ] seed %d pose %d: %.4f deg / %.4f mm, score %.2f vs %.2f, inliers "
                "%.2f, confident %d%s\n",
                int(seed), k, e.rot_deg, e.disp_mm, r->search.best_score, r->search.runner_up_score,
                r->search.inliers, r->search.confident ? 1 : 0, good ? "" : "  MISSED");
        }
    }
    std::printf(
        "[ sweep ] %d runs: %d within 0.05 deg / 0.02 mm (%.0f %%), %d confident, %d "
        "confident but wrong; %.2f s per run\n",
        runs, ok, 100.0 * ok / runs, confident, confident_wrong, total_s / runs);
    EXPECT_EQ(confident_wrong, 0);
}
