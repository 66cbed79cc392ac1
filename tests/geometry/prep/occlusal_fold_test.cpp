// Regression: an occlusal surface with tiny folds (a triangle facing down between up-facing
// neighbours, as deforming the CT tooth onto the scan crown leaves them: the pipeline's fused
// tooth of sample seed 1 has one, a sliver whose corner lies 5 µm past its opposite edge seen from
// above). The height field used to leave a gap there and the design refused every parameter set
// ("the occlusal cap reaches the edge of the surface seen from above"); folds up to
// kFoldToleranceMm are now untangled in the plane and the cap stays the tooth's own surface.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <unordered_map>

#include "geometry/prep/prep_fixture.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

using testing::prep::V3;

/// Replaces the up-facing triangle whose centroid is nearest `target` (seen along `axis`, among
/// those above `min_height` along it) by three: the edge (a, b) shared with its neighbour (b, a, d)
/// gets a new corner m at its midpoint moved `overhang_mm` past the edge towards d seen from above
/// and `lift_mm` along the axis, so that (a, b, m) faces down between up-facing (a, m, c), (m, b,
/// c) and (b, a, d): a fold whose overhang is `overhang_mm`. The mesh stays closed and manifold.
MeshArrays with_fold(MeshArrays m, const V3& axis, const V3& target, double min_height,
                     double overhang_mm, double lift_mm) {
    const V3 ez = axis.normalized();
    const V3 ex = ez.unitOrthogonal(), ey = ez.cross(ex);
    auto xy = [&](const V3& p) { return Eigen::Vector2d(p.dot(ex), p.dot(ey)); };
    std::size_t best = 0;
    double best_d = 1e300;
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
        const auto& t = m.triangles[f];
        const V3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
        const V3 n = (b - a).cross(c - a);
        const V3 g = (a + b + c) / 3.0;
        if (n.dot(ez) < 0.7 * n.norm() || g.dot(ez) < min_height) continue;
        const double d = (xy(g) - xy(target)).norm();
        if (d < best_d) {
            best_d = d;
            best = f;
        }
    }
    const auto t = m.triangles[best];
    // The longest edge seen from above is (a, b).
    int k = 0;
    double longest = 0;
    for (int i = 0; i < 3; ++i) {
        const double l = (xy(m.positions[t[(i + 1) % 3]]) - xy(m.positions[t[i]])).norm();
        if (l > longest) {
            longest = l;
            k = i;
        }
    }
    const std::uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
    const Eigen::Vector2d ab = xy(m.positions[b]) - xy(m.positions[a]);
    const Eigen::Vector2d right(ab.y(), -ab.x());  // away from c: towards the neighbour's d
    const Eigen::Vector2d r = right.normalized() * overhang_mm;
    const V3 mid = 0.5 * (m.positions[a] + m.positions[b]);
    const V3 p = mid + r.x() * ex + r.y() * ey + lift_mm * ez;
    const auto mv = static_cast<std::uint32_t>(m.positions.size());
    m.positions.push_back(p);
    m.triangles[best] = {a, b, mv};
    m.triangles.push_back({a, mv, c});
    m.triangles.push_back({mv, b, c});
    return m;
}

struct Folded {
    TriMesh mesh;
    MeshArrays arrays;
};

Folded folded(const MeshArrays& m) {
    Folded f;
    f.arrays = m;
    auto t = build_trimesh(m);
    EXPECT_TRUE(t) << t.error().message;
    if (t) f.mesh = std::move(*t);
    return f;
}

/// Designs with the default parameters and checks the result like the sample tests do.
void expect_designs(const PreparationInput& in, const MeshArrays& original,
                    const std::string& what) {
    auto d = design_preparation(in, PreparationParams{});
    ASSERT_TRUE(d) << what << ": " << d.error().message;
    const auto v = testing::prep::mesh_validity(d->mesh);
    EXPECT_EQ(v.open_edges, 0u) << what;
    EXPECT_EQ(v.nonmanifold_edges, 0u) << what;
    EXPECT_EQ(v.misoriented_edges, 0u) << what;
    auto si = find_self_intersections(d->mesh);
    ASSERT_TRUE(si) << what;
    EXPECT_EQ(si->intersecting_pairs, 0u) << what;
    const TriangleBvh bvh(original);
    // Smoothing 0: the cap is the folded tooth's own surface shifted, so the depth along the axis
    // stays exact up to the fold's lift (a ray from under the overhang meets the lower sheet).
    PreparationParams p0;
    p0.fissure_smoothing_mm = 0.0;
    auto d0 = design_preparation(in, p0);
    ASSERT_TRUE(d0) << what << " (smoothing 0): " << d0.error().message;
    const auto depth0 = testing::prep::occlusal_depth_errors(*d0, bvh, p0.occlusal_reduction_mm);
    EXPECT_LT(depth0.max_abs, 0.003) << what;
    std::printf("[ %-28s ] smoothing 0: depth error max %.1e mm\n", what.c_str(), depth0.max_abs);
}

TEST(PreparationOcclusalFolds, TinyFoldsOnTheAnalyticDomeAreAbsorbed) {
    const auto tooth = testing::prep::analytic_tooth(testing::prep::AnalyticOutline::Circle);
    MeshArrays m = to_arrays(tooth.mesh);
    // Three folds of 5, 10 and 15 µm (the fused tooth's was 5 µm), one lifted, one sunk.
    m = with_fold(m, tooth.axis.direction, V3(0.3, 0.2, 0), 3.0, 0.005, 0.0);
    m = with_fold(m, tooth.axis.direction, V3(-1.5, 1.0, 0), 3.0, 0.010, 0.002);
    m = with_fold(m, tooth.axis.direction, V3(1.0, -2.0, 0), 3.0, 0.015, -0.002);
    const Folded f = folded(m);
    PreparationInput in;
    in.tooth = &f.mesh;
    in.margin = tooth.margin;
    in.axis = tooth.axis;
    expect_designs(in, f.arrays, "analytic dome, 3 folds");
}

TEST(PreparationOcclusalFolds, TinyFoldInTheSampleMolarsFossaIsAbsorbed) {
    auto a = make_molar(molar_params_from_seed(1));
    ASSERT_TRUE(a) << a.error().message;
    const MeshArrays orig = to_arrays(a->tooth);
    const V3 ez = a->axis_direction.normalized();
    double top = -1e300;
    for (const auto& p : orig.positions) top = std::max(top, (p - a->axis_origin).dot(ez));
    // Near the axis, in the upper 3 mm of the crown (the occlusal table).
    const double min_h = a->axis_origin.dot(ez) + top - 3.0;
    const MeshArrays m =
        with_fold(orig, ez, a->axis_origin + 0.4 * ez.unitOrthogonal(), min_h, 0.005, 0.0);
    const Folded f = folded(m);
    PreparationInput in;
    in.tooth = &f.mesh;
    in.margin = a->gingival_margin;
    in.axis.origin = a->axis_origin;
    in.axis.direction = a->axis_direction;
    expect_designs(in, f.arrays, "sample seed 1, one fold");
}

TEST(PreparationOcclusalFolds, AnOverhangBeyondTheToleranceIsStillRefused) {
    const auto tooth = testing::prep::analytic_tooth(testing::prep::AnalyticOutline::Circle);
    const MeshArrays m =
        with_fold(to_arrays(tooth.mesh), tooth.axis.direction, V3(0.3, 0.2, 0), 3.0, 0.05, 0.0);
    const Folded f = folded(m);
    PreparationInput in;
    in.tooth = &f.mesh;
    in.margin = tooth.margin;
    in.axis = tooth.axis;
    auto d = design_preparation(in, PreparationParams{});
    ASSERT_FALSE(d);
    EXPECT_EQ(d.error().code, ErrorCode::InvalidInput) << d.error().message;
    EXPECT_NE(d.error().message.find("seen from above"), std::string::npos) << d.error().message;
}

}  // namespace
}  // namespace crownprep::geo
