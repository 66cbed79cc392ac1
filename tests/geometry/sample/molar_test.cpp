#include "geometry/sample/molar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

namespace crownprep::geo {
namespace {

using V3 = Eigen::Vector3d;

const MolarAnatomy& molar(std::uint64_t seed) {
    static std::map<std::uint64_t, MolarAnatomy> cache;
    auto it = cache.find(seed);
    if (it == cache.end()) {
        auto r = make_molar(molar_params_from_seed(seed));
        EXPECT_TRUE(r) << r.error().message;
        it = cache.emplace(seed, r ? std::move(*r) : MolarAnatomy{}).first;
    }
    return it->second;
}

double signed_volume(const TriMesh& m) {
    double vol = 0;
    for (auto f : m.faces()) {
        V3 p[3];
        int k = 0;
        for (auto v : f.vertices()) p[k++] = to_eigen(m.point(v));
        vol += p[0].dot(p[1].cross(p[2])) / 6.0;
    }
    return vol;
}

std::size_t boundary_edges(const TriMesh& m) {
    std::size_t n = 0;
    for (auto e : m.edges()) n += m.is_boundary(e);
    return n;
}

bool all_vertices_manifold(const TriMesh& m) {
    for (auto v : m.vertices())
        if (!m.is_manifold(v)) return false;
    return true;
}

V3 closest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c) {
    // Ericson, Real-Time Collision Detection, 5.1.5.
    const V3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const V3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
    const V3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

double distance_to_mesh(const TriMesh& m, const V3& p) {
    double best = 1e9;
    for (auto f : m.faces()) {
        V3 q[3];
        int k = 0;
        for (auto v : f.vertices()) q[k++] = to_eigen(m.point(v));
        if ((q[0] - p).squaredNorm() > 1.0) continue;  // edges are ~0.1 mm: far faces cannot win
        best = std::min(best, (closest_on_triangle(p, q[0], q[1], q[2]) - p).norm());
    }
    return best;
}

// Ray parity along +x (a slightly skewed ray avoids edge hits).
bool inside(const TriMesh& m, const V3& p) {
    const V3 dir = V3(1.0, 1e-3, 2e-3).normalized();
    int hits = 0;
    for (auto f : m.faces()) {
        V3 q[3];
        int k = 0;
        for (auto v : f.vertices()) q[k++] = to_eigen(m.point(v));
        const V3 e1 = q[1] - q[0], e2 = q[2] - q[0], h = dir.cross(e2);
        const double a = e1.dot(h);
        if (std::abs(a) < 1e-14) continue;
        const V3 s = p - q[0];
        const double u = s.dot(h) / a;
        if (u < 0 || u > 1) continue;
        const V3 qq = s.cross(e1);
        const double v = dir.dot(qq) / a;
        if (v < 0 || u + v > 1) continue;
        if (e2.dot(qq) / a > 0) ++hits;
    }
    return hits % 2 == 1;
}

// Number of loops in the section of `m` by the plane z_local = z (local frame of the anatomy).
int section_loops(const MolarAnatomy& a, double z) {
    const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
    const TriMesh& m = a.tooth;
    std::vector<double> h(m.n_vertices());
    for (auto v : m.vertices()) h[v.idx()] = (to_local * to_eigen(m.point(v))).z() - z;
    std::vector<int> parent(m.n_edges());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    };
    std::set<int> crossing;
    for (auto f : m.faces()) {
        std::vector<int> cut;
        for (auto he : f.halfedges()) {
            const double h0 = h[he.from().idx()], h1 = h[he.to().idx()];
            if ((h0 < 0) != (h1 < 0)) cut.push_back(he.edge().idx());
        }
        if (cut.size() == 2) {
            parent[find(cut[0])] = find(cut[1]);
            crossing.insert(cut[0]);
            crossing.insert(cut[1]);
        }
    }
    std::set<int> roots;
    for (int e : crossing) roots.insert(find(e));
    return static_cast<int>(roots.size());
}

struct LocalExtents {
    BoundingBox crown, all;
};

LocalExtents extents(const MolarAnatomy& a) {
    const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
    LocalExtents e;
    for (auto v : a.tooth.vertices()) {
        const V3 q = to_local * to_eigen(a.tooth.point(v));
        e.all.extend(q);
        if (q.z() > 0.0) e.crown.extend(q);
    }
    return e;
}

TEST(MolarParams, SeedOneIsCanonical) {
    const MolarParams p = molar_params_from_seed(1);
    EXPECT_DOUBLE_EQ(p.mesiodistal_mm, 11.0);
    EXPECT_DOUBLE_EQ(p.buccolingual_mm, 10.0);
    EXPECT_DOUBLE_EQ(p.crown_tilt_rad, 0.0);
    EXPECT_GT(p.cusp_height_mm[3], p.cusp_height_mm[0]);  // lingual cusps taller
    EXPECT_GT(p.cusp_height_mm[0], p.cusp_height_mm[2]);  // the distal cusp is the smallest
}

TEST(MolarParams, SeedsVaryWithinNaturalRanges) {
    std::set<std::pair<double, double>> seen;
    for (std::uint64_t s = 1; s <= 20; ++s) {
        const MolarParams p = molar_params_from_seed(s);
        EXPECT_GE(p.mesiodistal_mm, 10.3);
        EXPECT_LE(p.mesiodistal_mm, 11.8);
        EXPECT_GE(p.buccolingual_mm, 9.5);
        EXPECT_LE(p.buccolingual_mm, 10.8);
        EXPECT_GE(p.crown_tilt_rad, 0.0);
        EXPECT_LE(p.crown_tilt_rad, 8.0 * M_PI / 180.0 + 1e-12);
        EXPECT_LE(std::abs(p.crown_rotation_rad), 15.0 * M_PI / 180.0 + 1e-12);
        seen.insert({p.mesiodistal_mm, p.buccolingual_mm});
        const MolarParams again = molar_params_from_seed(s);
        EXPECT_EQ(again.mesiodistal_mm, p.mesiodistal_mm);
        EXPECT_EQ(again.crown_rotation_rad, p.crown_rotation_rad);
    }
    EXPECT_EQ(seen.size(), 20u);
}

TEST(Molar, ToothIsClosedManifoldAndOutward) {
    const MolarAnatomy& a = molar(1);
    ASSERT_GT(a.tooth.n_faces(), 50000u);
    EXPECT_LT(a.tooth.n_faces(), 150000u);
    EXPECT_EQ(boundary_edges(a.tooth), 0u);
    EXPECT_TRUE(all_vertices_manifold(a.tooth));
    const double vol = signed_volume(a.tooth);
    EXPECT_GT(vol, 700.0);  // measured ~820 mm³ for seed 1: a lower first molar is ~700-1200
    EXPECT_LT(vol, 1300.0);
    double edge = 0;
    for (auto e : a.tooth.edges()) edge += a.tooth.calc_edge_length(e);
    edge /= static_cast<double>(a.tooth.n_edges());
    EXPECT_GT(edge, 0.07);
    EXPECT_LT(edge, 0.2);
}

TEST(Molar, DimensionsFollowTheParameters) {
    for (std::uint64_t s : {1u, 2u, 3u}) {
        const MolarAnatomy& a = molar(s);
        const LocalExtents e = extents(a);
        EXPECT_NEAR(e.crown.size().x(), a.params.mesiodistal_mm, 0.3) << "seed " << s;
        EXPECT_NEAR(e.crown.size().y(), a.params.buccolingual_mm, 0.3) << "seed " << s;
        // Crown height: buccal CEJ (the lowest CEJ point) to the highest cusp tip.
        const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
        double cej_min = 1e9;
        for (const V3& p : a.cej) cej_min = std::min(cej_min, (to_local * p).z());
        EXPECT_NEAR(e.all.max.z() - cej_min, a.params.crown_height_mm, 0.3) << "seed " << s;
        EXPECT_NEAR(-e.all.min.z(), a.params.root_length_mm, 0.4) << "seed " << s;
    }
}

TEST(Molar, TwoRootsBelowTheFurcation) {
    const MolarAnatomy& a = molar(1);
    EXPECT_EQ(section_loops(a, 2.0), 1);   // crown
    EXPECT_EQ(section_loops(a, -2.0), 1);  // root trunk, above the furcation
    EXPECT_EQ(section_loops(a, -6.0), 2);  // mesial and distal roots
    EXPECT_EQ(section_loops(a, -10.0), 2);
    EXPECT_EQ(section_loops(molar(4), -6.0), 2);
}

TEST(Molar, AxisIsTheRotatedLongAxis) {
    const MolarAnatomy& a = molar(2);
    EXPECT_NEAR(a.axis_direction.norm(), 1.0, 1e-12);
    EXPECT_NEAR(std::acos(a.axis_direction.z()), a.params.crown_tilt_rad, 1e-9);
    EXPECT_TRUE(a.axis_direction.isApprox(a.local_to_scan.linear() * V3::UnitZ()));
}

TEST(Molar, PulpIsClosedAndInsideWithDentin) {
    const MolarAnatomy& a = molar(1);
    ASSERT_GT(a.pulp.n_faces(), 1000u);
    EXPECT_EQ(boundary_edges(a.pulp), 0u);
    EXPECT_GT(signed_volume(a.pulp), 10.0);
    std::vector<V3> tooth_v;
    for (auto v : a.tooth.vertices()) tooth_v.push_back(to_eigen(a.tooth.point(v)));
    const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
    double min_chamber = 1e9, min_canal = 1e9;
    int k = 0;
    for (auto v : a.pulp.vertices()) {
        if (k++ % 40) continue;
        const V3 p = to_eigen(a.pulp.point(v));
        double d2 = 1e18;
        for (const V3& q : tooth_v) d2 = std::min(d2, (q - p).squaredNorm());
        const double d = std::sqrt(d2);
        double& worst = (to_local * p).z() > -1.0 ? min_chamber : min_canal;
        worst = std::min(worst, d);
    }
    EXPECT_GE(min_chamber, 1.5);  // chamber and horns: >= 1.5 mm of dentin (+ enamel)
    EXPECT_GE(min_canal, 0.5);    // canals in the tapering roots
    k = 0;
    for (auto v : a.pulp.vertices())
        if (k++ % 997 == 0) {
            EXPECT_TRUE(inside(a.tooth, to_eigen(a.pulp.point(v))));
        }
}

TEST(Molar, PolylinesAndLandmarksLieOnTheSurface) {
    const MolarAnatomy& a = molar(2);
    ASSERT_GE(a.cej.size(), 200u);
    ASSERT_GE(a.gingival_margin.size(), 200u);
    for (std::size_t i = 0; i < a.cej.size(); i += 17)
        EXPECT_LT(distance_to_mesh(a.tooth, a.cej[i]), 0.01);
    for (std::size_t i = 0; i < a.gingival_margin.size(); i += 17)
        EXPECT_LT(distance_to_mesh(a.tooth, a.gingival_margin[i]), 0.01);
    for (const V3& p : a.landmarks) EXPECT_LT(distance_to_mesh(a.tooth, p), 0.01);
    // Closed and evenly sampled: no jump longer than a few mesh edges.
    for (std::size_t i = 0; i < a.gingival_margin.size(); ++i)
        EXPECT_LT(
            (a.gingival_margin[i] - a.gingival_margin[(i + 1) % a.gingival_margin.size()]).norm(),
            0.5);
    // The margin runs 0.5-1 mm coronal to the CEJ; the CEJ scallops ~1-1.5 mm.
    const Eigen::Isometry3d to_local = a.local_to_scan.inverse();
    double cej_mean = 0, margin_mean = 0, cej_lo = 1e9, cej_hi = -1e9;
    for (const V3& p : a.cej) {
        const double z = (to_local * p).z();
        cej_mean += z / a.cej.size();
        cej_lo = std::min(cej_lo, z);
        cej_hi = std::max(cej_hi, z);
    }
    for (const V3& p : a.gingival_margin)
        margin_mean += (to_local * p).z() / a.gingival_margin.size();
    EXPECT_GT(margin_mean - cej_mean, 0.5);
    EXPECT_LT(margin_mean - cej_mean, 1.0);
    EXPECT_GT(cej_hi - cej_lo, 0.9);
    EXPECT_LT(cej_hi - cej_lo, 1.6);
    // Landmarks (three cusp tips and the central fossa) are far from coplanar.
    const double vol6 =
        (a.landmarks[1] - a.landmarks[0])
            .dot((a.landmarks[2] - a.landmarks[0]).cross(a.landmarks[3] - a.landmarks[0]));
    EXPECT_GT(std::abs(vol6), 5.0);
    for (const V3& p : a.landmarks) EXPECT_TRUE(a.above_cej(p));
}

TEST(Molar, EnamelThinsToZeroAtTheCej) {
    const MolarAnatomy& a = molar(1);
    const double t = a.params.enamel_thickness_mm;
    for (const V3& p : a.landmarks) {
        EXPECT_GT(a.enamel_thickness_at(p), 0.8 * t);
        EXPECT_LE(a.enamel_thickness_at(p), t + 1e-12);
    }
    const V3 apex = a.axis_origin - a.params.root_length_mm * a.axis_direction;
    EXPECT_EQ(a.enamel_thickness_at(apex), 0.0);
    EXPECT_FALSE(a.above_cej(apex));
    for (const V3& p : a.cej) EXPECT_LT(a.enamel_thickness_at(p), 0.05);
    // A copy without the cached shape answers the same.
    MolarAnatomy bare;
    bare.params = a.params;
    bare.local_to_scan = a.local_to_scan;
    EXPECT_DOUBLE_EQ(bare.enamel_thickness_at(a.landmarks[0]),
                     a.enamel_thickness_at(a.landmarks[0]));
}

TEST(Molar, DeterministicPerSeed) {
    auto r1 = make_molar(molar_params_from_seed(3));
    auto r2 = make_molar(molar_params_from_seed(3));
    ASSERT_TRUE(r1 && r2);
    ASSERT_EQ(r1->tooth.n_vertices(), r2->tooth.n_vertices());
    for (auto v : r1->tooth.vertices()) ASSERT_EQ(r1->tooth.point(v), r2->tooth.point(v));
    ASSERT_EQ(r1->gingival_margin.size(), r2->gingival_margin.size());
    EXPECT_EQ(r1->gingival_margin.front(), r2->gingival_margin.front());
}

TEST(Molar, TwentySeedsAreValidAndDifferent) {
    std::set<std::pair<std::size_t, long long>> morphologies;  // (vertex count, volume)
    for (std::uint64_t s = 1; s <= 20; ++s) {
        auto r = make_molar(molar_params_from_seed(s));
        ASSERT_TRUE(r) << "seed " << s << ": " << r.error().message;
        EXPECT_EQ(boundary_edges(r->tooth), 0u) << "seed " << s;
        const double vol = signed_volume(r->tooth);
        EXPECT_GT(vol, 650.0) << "seed " << s;
        EXPECT_LT(vol, 1300.0) << "seed " << s;
        const LocalExtents e = extents(*r);
        EXPECT_NEAR(e.crown.size().x(), r->params.mesiodistal_mm, 0.3) << "seed " << s;
        EXPECT_NEAR(e.crown.size().y(), r->params.buccolingual_mm, 0.3) << "seed " << s;
        EXPECT_GE(r->gingival_margin.size(), 200u);
        morphologies.insert({r->tooth.n_vertices(), std::llround(vol * 1000)});
    }
    EXPECT_EQ(morphologies.size(), 20u);
}

TEST(Molar, BadParametersAreInvalidInput) {
    MolarParams p = molar_params_from_seed(1);
    p.mesiodistal_mm = -1;
    auto r = make_molar(p);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
    p = molar_params_from_seed(1);
    p.root_length_mm = std::nan("");
    EXPECT_EQ(make_molar(p).error().code, ErrorCode::InvalidInput);
    p = molar_params_from_seed(1);
    p.cusp_height_mm[0] = 6.0;
    EXPECT_EQ(make_molar(p).error().code, ErrorCode::InvalidInput);
}

TEST(Molar, DefaultParamsUseCanonicalCusps) {
    auto r = make_molar(MolarParams{});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(boundary_edges(r->tooth), 0u);
}

TEST(Molar, CancelIsReported) {
    std::atomic<bool> stop{true};
    Progress progress;
    progress.cancel = &stop;
    auto r = make_molar(molar_params_from_seed(1), progress);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Cancelled);
}

}  // namespace
}  // namespace crownprep::geo
