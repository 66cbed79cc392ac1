#include "geometry/registration/align_icp.h"

#include <gtest/gtest.h>

#include "geometry/registration/registration_test_shapes.h"

namespace geo = crownprep::geo;
namespace ts = crownprep::testshapes;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

struct Pair {
    geo::TriMesh fixed, moving;
    Isometry3d truth;  // moving -> fixed
};

Pair make_pair(bool top_half_only) {
    Pair p;
    const geo::TriMesh shape = ts::bumpy_sphere(4, 5.0);
    p.truth = ts::peer_motion(Vector3d(0.2, -0.1, 0.3));
    p.moving = ts::transformed(shape, p.truth.inverse());
    p.fixed = top_half_only ? ts::keep_faces(shape, [](const Vector3d& x) { return x.z() > 0.0; })
                            : shape;
    return p;
}

}  // namespace

TEST(AlignIcp, PointToPlaneRecoversKnownMotion) {
    const Pair p = make_pair(false);
    auto r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity());
    ASSERT_TRUE(r) << r.error().message;
    const double rot = ts::rotation_error_deg(r->moving_to_fixed, p.truth);
    const double tr = ts::translation_error_mm(r->moving_to_fixed, p.truth);
    std::printf(
        "[ icp p2plane ] iterations %d rms %.3g mm rot err %.3g deg trans err %.3g mm overlap "
        "%.3f\n",
        r->iterations, r->rms_mm, rot, tr, r->overlap);
    EXPECT_LT(rot, 0.01);
    EXPECT_LT(tr, 0.001);
    EXPECT_TRUE(r->converged);
    EXPECT_LT(r->rms_mm, 1e-6);
    EXPECT_GT(r->overlap, 0.95);
    EXPECT_EQ(r->history.size(), static_cast<std::size_t>(r->iterations) + 1);
}

TEST(AlignIcp, PointToPointRecoversKnownMotion) {
    const Pair p = make_pair(false);
    geo::IcpOptions opt;
    opt.metric = geo::IcpMetric::PointToPoint;
    opt.max_iterations = 300;
    // Point-to-point ICP converges linearly and slides on a near-sphere (the peers' Open3D/PCL
    // point-to-point runs also stop 2.6 deg off from 5 deg): start it 0.5 deg / 0.1 mm away.
    Isometry3d start = p.truth;
    start.prerotate(Eigen::AngleAxisd(0.5 * M_PI / 180.0, Vector3d(0.3, -0.8, 0.5).normalized()));
    start.pretranslate(Vector3d(0.06, -0.05, 0.06));
    auto r = geo::align_icp(p.moving, p.fixed, start, opt);
    ASSERT_TRUE(r) << r.error().message;
    const double rot = ts::rotation_error_deg(r->moving_to_fixed, p.truth);
    const double tr = ts::translation_error_mm(r->moving_to_fixed, p.truth);
    std::printf("[ icp p2point ] iterations %d rms %.3g mm rot err %.3g deg trans err %.3g mm\n",
                r->iterations, r->rms_mm, rot, tr);
    EXPECT_LT(rot, 0.01);
    EXPECT_LT(tr, 0.001);
}

TEST(AlignIcp, ExactClosestPointMode) {
    const Pair p = make_pair(false);
    geo::IcpOptions opt;
    opt.exact_closest_point = true;
    auto r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_LT(ts::rotation_error_deg(r->moving_to_fixed, p.truth), 0.01);
    EXPECT_LT(ts::translation_error_mm(r->moving_to_fixed, p.truth), 0.001);
}

TEST(AlignIcp, TrimmingHandlesPartialOverlap) {
    const Pair p = make_pair(true);  // fixed = top half only (like a scan crown vs a CT tooth)
    geo::IcpOptions opt;
    opt.trim_fraction = 0.4;
    opt.max_iterations = 100;
    auto r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    ASSERT_TRUE(r) << r.error().message;
    const double rot = ts::rotation_error_deg(r->moving_to_fixed, p.truth);
    const double tr = ts::translation_error_mm(r->moving_to_fixed, p.truth);
    std::printf(
        "[ icp trimmed ] iterations %d rms %.3g mm rot err %.3g deg trans err %.3g mm overlap "
        "%.3f\n",
        r->iterations, r->rms_mm, rot, tr, r->overlap);
    EXPECT_LT(rot, 0.01);
    EXPECT_LT(tr, 0.001);
    EXPECT_LT(r->overlap, 0.5);
}

TEST(AlignIcp, DeterministicAndThreadIndependent) {
    const Pair p = make_pair(true);
    geo::IcpOptions opt;
    opt.trim_fraction = 0.4;
    opt.sample_stride = 3;
    auto a = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    auto b = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    opt.threads = 1;
    auto c = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    ASSERT_TRUE(a && b && c);
    EXPECT_EQ(a->moving_to_fixed.matrix(), b->moving_to_fixed.matrix());
    EXPECT_EQ(a->moving_to_fixed.matrix(), c->moving_to_fixed.matrix());
    EXPECT_EQ(a->iterations, b->iterations);
    ASSERT_EQ(a->history.size(), b->history.size());
    for (std::size_t i = 0; i < a->history.size(); ++i)
        EXPECT_EQ(a->history[i].matrix(), b->history[i].matrix());
}

TEST(AlignIcp, CallbackSeesEveryIteration) {
    const Pair p = make_pair(false);
    geo::IcpOptions opt;
    int calls = 0;
    opt.on_iteration = [&](int it, const Isometry3d&, double) { EXPECT_EQ(it, ++calls); };
    auto r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    ASSERT_TRUE(r);
    EXPECT_EQ(calls, r->iterations);
}

TEST(AlignIcp, BadInput) {
    const Pair p = make_pair(false);
    geo::TriMesh empty;
    auto r = geo::align_icp(empty, p.fixed, Isometry3d::Identity());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    r = geo::align_icp(p.moving, empty, Isometry3d::Identity());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    geo::IcpOptions opt;
    opt.trim_fraction = 0.0;
    r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), opt);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    // far apart: no pairs
    Isometry3d far = Isometry3d::Identity();
    far.translation() = Vector3d(100, 0, 0);
    r = geo::align_icp(p.moving, p.fixed, far);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::SolverFailed);
    // one triangle: no crash
    r = geo::align_icp(crownprep::fixtures::tetrahedron(), crownprep::fixtures::tetrahedron(),
                       Isometry3d::Identity());
    EXPECT_FALSE(r);
}

TEST(AlignIcp, Cancel) {
    const Pair p = make_pair(false);
    std::atomic<bool> stop{true};
    geo::Progress prog;
    prog.cancel = &stop;
    auto r = geo::align_icp(p.moving, p.fixed, Isometry3d::Identity(), {}, prog);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::Cancelled);
}

// A cap of a shape registered onto the whole shape shrunk by 0.05 mm along its normals (a CT
// iso-surface off the partial-volume midpoint): without the offset the cap sinks into the
// shrunk surface along its axis; with it the motion and the offset come out.
TEST(AlignIcp, NormalOffsetOfTheFixedSurfaceIsEstimated) {
    const geo::TriMesh shape = ts::bumpy_sphere(4, 5.0);
    geo::TriMesh shrunk = shape;
    shrunk.update_normals();
    for (auto v : shrunk.vertices()) shrunk.set_point(v, shrunk.point(v) - 0.05 * shrunk.normal(v));
    shrunk.update_normals();
    const Isometry3d truth =
        ts::peer_motion(Vector3d(0.2, -0.1, 0.3));  // cap frame -> shrunk frame
    const geo::TriMesh cap = ts::transformed(
        ts::keep_faces(shape, [](const Vector3d& x) { return x.z() > 2.0; }), truth.inverse());
    geo::IcpOptions opt;
    opt.exact_closest_point = true;
    opt.max_iterations = 200;
    auto plain = geo::align_icp(cap, shrunk, Isometry3d::Identity(), opt);
    opt.estimate_normal_offset = true;
    auto with_offset = geo::align_icp(cap, shrunk, Isometry3d::Identity(), opt);
    ASSERT_TRUE(plain && with_offset);
    const double plain_tr = ts::translation_error_mm(plain->moving_to_fixed, truth);
    const double rot = ts::rotation_error_deg(with_offset->moving_to_fixed, truth);
    const double tr = ts::translation_error_mm(with_offset->moving_to_fixed, truth);
    std::printf(
        "[ icp offset ] without: trans err %.4f mm; with: offset %.4f mm, rot err %.4f deg, trans "
        "err %.4f mm, "
        "%d iterations\n",
        plain_tr, with_offset->normal_offset_mm, rot, tr, with_offset->iterations);
    EXPECT_GT(plain_tr, 0.02);  // the bias the offset removes
    EXPECT_NEAR(with_offset->normal_offset_mm, 0.05, 0.005);
    EXPECT_LT(rot, 0.05);
    EXPECT_LT(tr, 0.005);
    EXPECT_EQ(plain->normal_offset_mm, 0.0);

    geo::IcpOptions bad = opt;
    bad.metric = geo::IcpMetric::PointToPoint;
    EXPECT_EQ(geo::align_icp(cap, shrunk, Isometry3d::Identity(), bad).error().code,
              geo::ErrorCode::InvalidInput);
}
