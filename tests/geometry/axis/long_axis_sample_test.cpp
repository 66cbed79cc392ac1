// The geodesic-layers long axis on the sample tooth against the generator's anatomical axis.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "geometry/axis/long_axis.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

TEST(LongAxisSample, GeodesicLayersAgainstTheTrueAxis) {
    auto a = make_molar(molar_params_from_seed(1));
    ASSERT_TRUE(a) << "the sample generator failed: " << a.error().message;
    const TriangleBvh bvh(a->tooth);
    const Eigen::Vector3d dir = a->axis_direction.normalized();
    auto hit = bvh.intersect(a->axis_origin + 40.0 * dir, -dir);  // the occlusal point on the axis
    ASSERT_TRUE(hit);
    const MeshArrays arrays = to_arrays(a->tooth);
    auto heat = HeatGeodesics::create(arrays);
    ASSERT_TRUE(heat) << heat.error().message;
    struct Variant {
        const char* name;
        int layers, first, last;
    };
    double paper_angle = 0;
    for (const Variant& v : {Variant{"paper: 10 layers, all", 10, 0, -1}, Variant{"10 layers, 1..8", 10, 1, 8},
                             Variant{"10 layers, 2..7", 10, 2, 7}, Variant{"20 layers, all", 20, 0, -1},
                             Variant{"20 layers, 2..15", 20, 2, 15}}) {
        AxisOptions opt;
        opt.layers = v.layers;
        opt.first_layer = v.first;
        opt.last_layer = v.last;
        auto r = long_axis_from_geodesics(*heat, arrays, hit->point, opt);
        ASSERT_TRUE(r) << r.error().message;
        const double angle = std::acos(std::clamp(r->direction.dot(dir), -1.0, 1.0)) * 180 / std::numbers::pi;
        const Eigen::Vector3d w = a->axis_origin - r->origin;
        const double offset = (w - w.dot(r->direction) * r->direction).norm();
        std::printf("[ sample axis, %-22s ] angle %.3f deg, offset %.3f mm, fit rms %.3f mm\n", v.name, angle, offset,
                    r->rms_mm);
        if (v.first == 0 && v.layers == 10) paper_angle = angle;
        EXPECT_GT(r->direction.dot(dir), 0.0);
    }
    EXPECT_LT(paper_angle, 10.0);  // a sanity bound; the figures above are the result
}

}  // namespace
}  // namespace crownprep::geo
