// Regression: a cluster of margin points within a µm of each other, as the cut along the margin
// leaves on a coarse mesh with slivers (the pipeline's fused tooth of sample seed 2: ~100 cut
// vertices within 0.3 µm, stepping back and forth). The outline normals there were oriented by
// the step between immediate neighbours, which is noise in such a cluster: some pointed inward, the
// inner shoulder outline jumped 2 mm outward and back, and every design was refused ("a 1.00 mm
// shoulder is wider than the tooth allows ... folds over there", named at the loop's first point
// instead of the cluster). Normals are now oriented by the chord of their ±0.5 mm window. The
// star-shaping sweep also failed when the loop's first point (wherever the cut's boundary walk
// began) fell inside such a cluster; it now starts after the largest forward step, so the design
// does not depend on where the loop starts.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/prep/detail/margin_outline.h"
#include "geometry/prep/prep_fixture.h"
#include "geometry/prep/preparation_designer.h"

namespace crownprep::geo {
namespace {

using testing::prep::AnalyticOutline;
using testing::prep::AnalyticTooth;
using testing::prep::V2;
using testing::prep::V3;

constexpr double kPi = std::numbers::pi;

/// Where the q-th of k cluster points lies along the outline, in units of the cluster's spread:
/// back and forth, or (`drift`, like the seed-2 cut: each step 1.13 times the last) drifting
/// steadily backwards.
double cluster_offset(int q, int k, bool drift) {
    if (!drift) return std::sin(0.7 * q);
    return -(std::pow(1.13, q) - 1.0) / (std::pow(1.13, k - 1) - 1.0);
}

/// A circle of radius 5 mm with `n` points counter-clockwise, and after point `at` a cluster of
/// `k` points within `spread_mm` of the midpoint to the next point (cluster_offset).
std::vector<V2> circle_with_cluster(int n, int at, int k, double spread_mm, bool drift) {
    std::vector<V2> out;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        out.emplace_back(5 * std::cos(a), 5 * std::sin(a));
        if (i == at) {
            const double am = 2 * kPi * (i + 0.5) / n;
            for (int q = 0; q < k; ++q) {
                const double s = spread_mm * cluster_offset(q, k, drift);
                out.emplace_back(5 * std::cos(am + s / 5), 5 * std::sin(am + s / 5));
            }
        }
    }
    return out;
}

TEST(PreparationMarginCluster, OutlineNormalsPointOutwardThroughAMicronCluster) {
    for (bool drift : {false, true})
        for (double spread : {1e-9, 3e-7, 1e-4}) {
            const auto xy = circle_with_cluster(160, 40, 100, spread, drift);
            const auto normals = prep_detail::outline_normals(xy, 0.5);
            ASSERT_EQ(normals.size(), xy.size());
            double worst = 1.0;
            for (std::size_t i = 0; i < xy.size(); ++i)
                worst = std::min(worst, normals[i].dot(xy[i].normalized()));
            // The exact normal is radial; the ±0.5 mm window over a 5 mm circle is exact up to the
            // cluster's weight (zero length), so within 1e-6 of radial.
            EXPECT_GT(worst, 1.0 - 1e-6) << "spread " << spread << " mm";
        }
}

TEST(PreparationMarginCluster, StarShapingDoesNotDependOnTheLoopStart) {
    // Back-steps of up to 0.3 µm inside the cluster; tangents: counter-clockwise unit.
    for (bool drift : {false, true}) {
        const auto base = circle_with_cluster(160, 40, 100, 3e-7, drift);
        const std::size_t n = base.size();
        auto tangents_of = [](const std::vector<V2>& xy) {
            std::vector<V2> t(xy.size());
            for (std::size_t i = 0; i < xy.size(); ++i)
                t[i] = V2(-xy[i].y(), xy[i].x()).normalized();
            return t;
        };
        std::vector<V2> ref = base;
        const double ref_moved = prep_detail::make_star_shaped(ref, tangents_of(base), 2e-6);
        ASSERT_LT(ref_moved, 1e-3);
        // Every start, in particular each one inside the cluster (indices 41..140).
        for (std::size_t start = 0; start < n; ++start) {
            std::vector<V2> xy(base.begin() + static_cast<std::ptrdiff_t>(start), base.end());
            xy.insert(xy.end(), base.begin(), base.begin() + static_cast<std::ptrdiff_t>(start));
            std::size_t worst = n;
            const double moved = prep_detail::make_star_shaped(xy, tangents_of(xy), 2e-6, &worst);
            ASSERT_LT(moved, 1e-3) << "start " << start << ", failed at " << worst;
            EXPECT_NEAR(moved, ref_moved, 1e-15) << "start " << start;
            int bad = -1;
            EXPECT_EQ(prep_detail::outline_winding(xy, bad), 1);
            EXPECT_EQ(bad, -1) << "start " << start;
            double diff = 0.0;
            for (std::size_t i = 0; i < n; ++i)
                diff = std::max(diff, (xy[i] - ref[(i + start) % n]).norm());
            EXPECT_LT(diff, 1e-15) << "start " << start;
        }
    }
}

/// The analytic circle tooth with `k` extra mesh vertices in a sliver fan on the margin edge
/// after margin point `at`: within `spread_mm` of the edge's midpoint, stepping back and forth
/// along it (some fan triangles fold over, as slivers of a fused mesh do), and the margin running
/// through them. The mesh stays closed and manifold.
struct ClusterTooth {
    AnalyticTooth tooth;
    MeshArrays arrays;
};

ClusterTooth with_margin_cluster(const AnalyticTooth& clean, int at, int k, double spread_mm,
                                 bool drift) {
    ClusterTooth out;
    MeshArrays m = to_arrays(clean.mesh);
    auto index_of = [&](const V3& p) {
        for (std::size_t v = 0; v < m.positions.size(); ++v)
            if (m.positions[v] == p) return static_cast<std::uint32_t>(v);
        return static_cast<std::uint32_t>(m.positions.size());
    };
    const std::size_t nm = clean.margin.size();
    const V3 pa = clean.margin[static_cast<std::size_t>(at)];
    const V3 pb = clean.margin[static_cast<std::size_t>(at + 1) % nm];
    const std::uint32_t A = index_of(pa), B = index_of(pb);
    const V3 mid = 0.5 * (pa + pb), dir = (pb - pa).normalized();
    std::vector<std::uint32_t> cluster;
    std::vector<V3> cluster_pos;
    for (int q = 0; q < k; ++q) {
        const V3 p = mid + spread_mm * cluster_offset(q, k, drift) * dir;
        cluster.push_back(static_cast<std::uint32_t>(m.positions.size()));
        m.positions.push_back(p);
        cluster_pos.push_back(p);
    }
    std::vector<std::array<std::uint32_t, 3>> tris;
    for (const auto& t : m.triangles) {
        int e = -1;  // the corner where the edge A->B or B->A starts
        bool forward = false;
        for (int c = 0; c < 3; ++c) {
            const auto u = t[static_cast<std::size_t>(c)],
                       w = t[static_cast<std::size_t>(c + 1) % 3];
            if ((u == A && w == B) || (u == B && w == A)) {
                e = c;
                forward = u == A;
            }
        }
        if (e < 0) {
            tris.push_back(t);
            continue;
        }
        const std::uint32_t opp = t[static_cast<std::size_t>(e + 2) % 3];
        std::vector<std::uint32_t> chain{A};
        chain.insert(chain.end(), cluster.begin(), cluster.end());
        chain.push_back(B);
        if (!forward) std::reverse(chain.begin(), chain.end());
        for (std::size_t s = 0; s + 1 < chain.size(); ++s)
            tris.push_back({chain[s], chain[s + 1], opp});
    }
    m.triangles = tris;
    out.arrays = m;
    out.tooth.mesh = *build_trimesh(m);
    out.tooth.axis = clean.axis;
    for (std::size_t i = 0; i < nm; ++i) {
        out.tooth.margin.push_back(clean.margin[i]);
        if (i == static_cast<std::size_t>(at))
            out.tooth.margin.insert(out.tooth.margin.end(), cluster_pos.begin(), cluster_pos.end());
    }
    return out;
}

TEST(PreparationMarginCluster, AFoldedRootAtTheMarginIsDetected) {
    // The analytic tooth's z = 0 ring as the "root boundary": clean, then with one ring vertex
    // moved onto a triangle two columns away (its triangles now cross that one), then with a
    // ring vertex a nanometre from a non-adjacent one (the runaway cut's near-contacts).
    const AnalyticTooth t = testing::prep::analytic_tooth(AnalyticOutline::Circle, 64);
    MeshArrays m = to_arrays(t.mesh);
    std::vector<std::uint32_t> ring;
    for (const V3& p : t.margin)
        for (std::size_t v = 0; v < m.positions.size(); ++v)
            if (m.positions[v] == p) ring.push_back(static_cast<std::uint32_t>(v));
    ASSERT_EQ(ring.size(), t.margin.size());
    EXPECT_FALSE(prep_detail::root_folds_at_boundary(m, ring));
    {
        MeshArrays f = m;
        const V3 a = f.positions[ring[10]], b = f.positions[ring[11]];
        const V3 up(0, 0, 0.25);  // the next ring up
        f.positions[ring[8]] = (a + b + (b + up)) / 3.0;
        EXPECT_TRUE(prep_detail::root_folds_at_boundary(f, ring));
    }
    {
        MeshArrays f = m;
        f.positions[ring[20]] = f.positions[ring[30]] + V3(0, 0, 1e-10);
        EXPECT_TRUE(prep_detail::root_folds_at_boundary(f, ring));
    }
}

TEST(PreparationMarginCluster, SliverClusterOnTheMarginDesignsLikeTheCleanTooth) {
    const AnalyticTooth clean = testing::prep::analytic_tooth(AnalyticOutline::Circle);
    const PreparationParams params;  // 2 mm / 1 mm / 6°, smoothing 0.08
    PreparationInput in;
    in.tooth = &clean.mesh;
    in.margin = clean.margin;
    in.axis = clean.axis;
    auto ref = design_preparation(in, params);
    ASSERT_TRUE(ref) << ref.error().message;
    for (const auto& [at, drift] : {std::pair{0, true}, std::pair{200, false}}) {
        const ClusterTooth ct = with_margin_cluster(clean, at, 100, 3e-7, drift);
        ASSERT_EQ(ct.tooth.mesh.n_faces(), clean.mesh.n_faces() + 2 * 100);
        // The margin's first point elsewhere (the cut itself refuses to start inside the
        // cluster: "the next loop point is out of reach"), which moves where the root's boundary
        // loop starts.
        const std::size_t n = ct.tooth.margin.size();
        for (std::size_t start : {std::size_t{0}, static_cast<std::size_t>(at) + 101, n - 1}) {
            PreparationInput ci;
            ci.tooth = &ct.tooth.mesh;
            ci.margin = ct.tooth.margin;
            std::rotate(ci.margin.begin(), ci.margin.begin() + static_cast<std::ptrdiff_t>(start),
                        ci.margin.end());
            ci.axis = clean.axis;
            auto d = design_preparation(ci, params);
            ASSERT_TRUE(d) << "cluster after " << at << ", start " << start << ": "
                           << d.error().message;
            // The cluster has no extent: the same preparation as the clean tooth's.
            EXPECT_NEAR(d->figures.prepared_volume_mm3, ref->figures.prepared_volume_mm3, 1e-3);
            EXPECT_NEAR(d->figures.min_abutment_height_mm, ref->figures.min_abutment_height_mm,
                        1e-4);
            // Every inner shoulder point 1 mm inside the 5 mm circle.
            double worst = 0.0;
            for (const V3& c : d->inner_shoulder_loop)
                worst = std::max(worst, std::abs(c.head<2>().norm() - 4.0));
            EXPECT_LT(worst, 1e-3) << "cluster after " << at << ", start " << start;
            const auto v = testing::prep::mesh_validity(d->mesh);
            EXPECT_EQ(v.open_edges, 0u);
            EXPECT_EQ(v.nonmanifold_edges, 0u);
            EXPECT_EQ(v.misoriented_edges, 0u);
        }
    }
}

}  // namespace
}  // namespace crownprep::geo
