// The enamel segmented from the synthetic CBCT of the sample molar against the generator's enamel
// (the part of the tooth less than enamel_thickness_at(p) below its surface).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "geometry/mesh_ops/components.h"
#include "geometry/sample/cbct_phantom.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"
#include "geometry/volume/enamel.h"

namespace crownprep::geo {
namespace {

/// Signed distance to a closed mesh by the nearest triangle's normal (< 0 inside).
struct SignedDistance {
    explicit SignedDistance(const TriMesh& m) : arrays(to_arrays(m)), bvh(arrays) {}
    double operator()(const Eigen::Vector3d& p) const {
        const auto cp = bvh.closest_point(p);
        const auto& t = arrays.triangles[cp->triangle];
        const Eigen::Vector3d n = (arrays.positions[t[1]] - arrays.positions[t[0]])
                                      .cross(arrays.positions[t[2]] - arrays.positions[t[0]]);
        return (p - cp->point).dot(n) > 0.0 ? cp->distance : -cp->distance;
    }
    MeshArrays arrays;
    TriangleBvh bvh;
};

TEST(Enamel, SampleMolarEnamelFromItsCbct) {
    auto a = make_molar(molar_params_from_seed(1));
    ASSERT_TRUE(a) << a.error().message;
    // CT frame = scan frame: the phantom renders the anatomy where it is.
    auto volume = synthesize_cbct(*a, Eigen::Isometry3d::Identity());
    ASSERT_TRUE(volume) << volume.error().message;
    auto enamel = segment_enamel(*volume, a->tooth);
    ASSERT_TRUE(enamel) << enamel.error().message;
    const double measured = signed_volume(*enamel);

    // The generator's enamel volume, on a 0.1 mm grid over the crown.
    const SignedDistance tooth(a->tooth);
    const Eigen::Vector3d dir = a->axis_direction.normalized();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& p : tooth.arrays.positions)
        if ((p - a->axis_origin).dot(dir) > -1.0) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double h = 0.1;
    double truth = 0.0;
    for (double x = lo.x(); x <= hi.x(); x += h)
        for (double y = lo.y(); y <= hi.y(); y += h)
            for (double z = lo.z(); z <= hi.z(); z += h) {
                const Eigen::Vector3d p(x, y, z);
                const double s = tooth(p);
                if (s < 0.0 && -s < a->enamel_thickness_at(p)) truth += h * h * h;
            }
    std::printf(
        "[ enamel ] from the CBCT %.1f mm3, the generator's %.1f mm3 (%+.1f %%), %zu faces\n",
        measured, truth, 100.0 * (measured - truth) / truth, enamel->n_faces());
    // The 2000 HU threshold lies nearer dentine (1700) than enamel (2800), and the blur rounds the
    // thin cervical enamel away: within 15 %.
    EXPECT_NEAR(measured, truth, 0.15 * truth);

    // Every part of it lies in the tooth, and no enamel below the CEJ (1 mm of blur allowed).
    const MeshArrays e = to_arrays(*enamel);
    double cej = 0.0;
    for (const auto& p : a->cej) cej += (p - a->axis_origin).dot(dir);
    cej /= static_cast<double>(a->cej.size());
    int outside = 0, below = 0;
    for (const auto& p : e.positions) {
        if (tooth(p) > 0.3) ++outside;
        if ((p - a->axis_origin).dot(dir) < cej - 1.0) ++below;
    }
    EXPECT_EQ(outside, 0);
    EXPECT_EQ(below, 0);
}

TEST(Enamel, NoEnamelAndBadInputAreErrors) {
    auto a = make_molar(molar_params_from_seed(1));
    ASSERT_TRUE(a);
    CbctPhantomOptions po;
    po.voxel_mm = 0.4;
    auto volume = synthesize_cbct(*a, Eigen::Isometry3d::Identity(), po);
    ASSERT_TRUE(volume);
    EnamelOptions too_high;
    too_high.enamel_hu = 3500;  // above every tissue
    auto none = segment_enamel(*volume, a->tooth, too_high);
    ASSERT_FALSE(none);
    EXPECT_EQ(none.error().code, ErrorCode::NotFound);
    EXPECT_NE(none.error().message.find("3500"), std::string::npos) << none.error().message;
    auto empty = segment_enamel(*volume, TriMesh{});
    ASSERT_FALSE(empty);
    EXPECT_EQ(empty.error().code, ErrorCode::InvalidInput);
    EnamelOptions nan;
    nan.enamel_hu = std::nan("");
    auto bad = segment_enamel(*volume, a->tooth, nan);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, ErrorCode::InvalidInput);
}

}  // namespace
}  // namespace crownprep::geo
