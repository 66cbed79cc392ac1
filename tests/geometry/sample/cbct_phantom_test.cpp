#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>
#include <iostream>
#include <optional>

#include "fixtures/fixtures.h"
#include "geometry/sample/cbct_phantom.h"
#include "geometry/volume/voxelize.h"

namespace geo = crownprep::geo;
using namespace crownprep::fixtures;

namespace {

/// Ellipsoid of semi-axes `r` centred at `c`, from an icosphere.
geo::TriMesh ellipsoid(int level, const Eigen::Vector3d& r, const Eigen::Vector3d& c) {
    geo::TriMesh m = icosphere(level, 1.0);
    for (auto v : m.vertices()) m.set_point(v, geo::to_point(c + r.cwiseProduct(geo::to_eigen(m.point(v)))));
    m.update_normals();
    return m;
}

std::vector<Eigen::Vector3d> ring(double radius, double z, int n) {
    std::vector<Eigen::Vector3d> out;
    for (int t = 0; t < n; ++t) {
        const double a = 2 * M_PI * t / n;
        out.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
    }
    return out;
}

/// A "tooth": ellipsoid (4, 4, 8) mm centred at z = -2 (crown top z = 6, apex z = -10), CEJ ring at
/// z = 0, gingival margin at z = 1, pulp ellipsoid (1.2, 1.2, 2.5) at z = -6.
geo::MolarAnatomy synthetic_tooth() {
    geo::MolarAnatomy a;
    a.params.enamel_thickness_mm = 1.5;
    a.tooth = ellipsoid(4, {4, 4, 8}, {0, 0, -2});
    a.pulp = ellipsoid(3, {1.2, 1.2, 2.5}, {0, 0, -6});
    a.cej = ring(4 * std::sqrt(1 - 4.0 / 64), 0.0, 128);
    a.gingival_margin = ring(4 * std::sqrt(1 - 9.0 / 64), 1.0, 128);
    return a;
}

Eigen::Isometry3d scan_to_ct() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(40, -25, 80));
    T.rotate(Eigen::AngleAxisd(25 * M_PI / 180, Eigen::Vector3d(1, -0.5, 0.3).normalized()));
    return T;
}

/// First hit of the ray o + t d (t > 0) with the mesh (Möller–Trumbore, brute force).
std::optional<double> ray_hit(const geo::TriMesh& m, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    std::optional<double> best;
    for (auto f : m.faces()) {
        Eigen::Vector3d p[3];
        int n = 0;
        for (auto v : m.fv_range(f)) p[n++] = geo::to_eigen(m.point(v));
        const Eigen::Vector3d e1 = p[1] - p[0], e2 = p[2] - p[0], q = d.cross(e2);
        const double det = e1.dot(q);
        if (std::abs(det) < 1e-14) continue;
        const Eigen::Vector3d s = o - p[0];
        const double u = s.dot(q) / det;
        if (u < 0 || u > 1) continue;
        const Eigen::Vector3d r = s.cross(e1);
        const double w = d.dot(r) / det;
        if (w < 0 || u + w > 1) continue;
        const double t = e2.dot(r) / det;
        if (t > 0 && (!best || t < *best)) best = t;
    }
    return best;
}

/// Distance along the scan-frame ray where the CT value falls through `threshold` (outermost
/// crossing near `t_hint`), by linear interpolation between samples 0.02 mm apart.
std::optional<double> iso_crossing(const geo::Volume& v, const Eigen::Isometry3d& T, const Eigen::Vector3d& o,
                                   const Eigen::Vector3d& d, double t_hint, double threshold) {
    const double step = 0.02;
    std::optional<double> found;
    double prev_t = t_hint - 1.0, prev = v.sample_hu(T * (o + prev_t * d));
    for (double t = prev_t + step; t <= t_hint + 1.0; t += step) {
        const double cur = v.sample_hu(T * (o + t * d));
        if (prev >= threshold && cur < threshold) found = prev_t + (prev - threshold) / (prev - cur) * (t - prev_t);
        prev = cur;
        prev_t = t;
    }
    return found;
}

double hu_at(const geo::Volume& v, const Eigen::Vector3d& p_scan) { return v.sample_hu(scan_to_ct() * p_scan); }

}  // namespace

TEST(CbctPhantom, TissueValuesAtKnownPoints) {
    const auto anatomy = synthetic_tooth();
    const auto t0 = std::chrono::steady_clock::now();
    auto v = geo::synthesize_cbct(anatomy, scan_to_ct(), {});
    const auto t1 = std::chrono::steady_clock::now();
    ASSERT_TRUE(v) << v.error().message;
    std::cout << "[timing] phantom " << v->dims[0] << "x" << v->dims[1] << "x" << v->dims[2] << ": "
              << std::chrono::duration<double>(t1 - t0).count() << " s\n";
    EXPECT_TRUE(geo::validate_volume(*v));
    EXPECT_LT((v->direction - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(v->spacing_mm.x(), 0.25, 1e-12);
    const geo::CbctTissueHu hu;
    EXPECT_NEAR(hu_at(*v, {0, 0, -2}), hu.dentin, 100);           // centre: dentin
    EXPECT_NEAR(hu_at(*v, {0, 0, 5.4}), hu.enamel, 150);          // 0.6 mm under the crown top: enamel
    EXPECT_NEAR(hu_at(*v, {2.5, 0, 3.5}), hu.enamel, 150);        // crown side, inside the enamel layer
    EXPECT_NEAR(hu_at(*v, {0, 0, -6}), hu.pulp, 100);             // pulp
    EXPECT_NEAR(hu_at(*v, {2.0, 0, -8}), hu.dentin, 100);         // root dentin, below the CEJ: no enamel
    EXPECT_NEAR(hu_at(*v, {0, 0, 9.5}), hu.air, 100);             // above the crown: air
    EXPECT_NEAR(hu_at(*v, {0, 3.5, -8}), hu.cancellous_bone, 100);
    EXPECT_NEAR(hu_at(*v, {0, 4.5, -8}), hu.cortical_bone, 100);  // within 1 mm of the lingual bone face
    EXPECT_NEAR(hu_at(*v, {6.5, 0, -2.25}), hu.cortical_bone, 100);  // 0.5 mm under the crest, mesial of the tooth
    EXPECT_NEAR(hu_at(*v, {6.5, 0, -5.0}), hu.cancellous_bone, 100);
    EXPECT_NEAR(hu_at(*v, {0, 5.8, -8}), hu.soft_tissue, 100);    // mucosa over the bone
    EXPECT_NEAR(hu_at(*v, {4.5, 0, 0.5}), hu.soft_tissue, 100);   // gingiva next to the crown
}

TEST(CbctPhantom, PdlIsAThinGapAroundTheRoot) {
    const auto anatomy = synthetic_tooth();
    geo::CbctPhantomOptions o;
    o.blur_sigma_mm = 0;
    o.noise_hu = 0;
    auto v = geo::synthesize_cbct(anatomy, scan_to_ct(), o);
    ASSERT_TRUE(v) << v.error().message;
    auto sd = geo::signed_distance_field(anatomy.tooth, scan_to_ct(), v->grid());
    ASSERT_TRUE(sd);
    const Eigen::Isometry3d ct_to_scan = scan_to_ct().inverse();
    int pdl = 0, checked = 0;
    for (std::size_t t = 0; t < v->hu.size(); ++t) {
        const double d = (*sd)[t];
        if (d < 0.13 || d > 0.19) continue;
        const int i = int(t % v->dims[0]), j = int(t / v->dims[0] % v->dims[1]), k = int(t / (std::size_t(v->dims[0]) * v->dims[1]));
        const Eigen::Vector3d ps = ct_to_scan * v->voxel_to_patient(Eigen::Vector3d(i, j, k));
        if (ps.z() > -2.5 || std::abs(ps.y()) > 3.5) continue;  // well below the crest, inside the ridge
        ++checked;
        pdl += v->hu[t] == std::int16_t(o.hu.pdl);
    }
    EXPECT_GT(checked, 100);
    EXPECT_EQ(pdl, checked);
}

TEST(CbctPhantom, DeterministicPerSeed) {
    const auto anatomy = synthetic_tooth();
    geo::CbctPhantomOptions o;
    o.voxel_mm = 0.4;
    auto a = geo::synthesize_cbct(anatomy, scan_to_ct(), o);
    auto b = geo::synthesize_cbct(anatomy, scan_to_ct(), o);
    o.seed = 2;
    auto c = geo::synthesize_cbct(anatomy, scan_to_ct(), o);
    ASSERT_TRUE(a && b && c);
    EXPECT_TRUE(a->hu == b->hu);
    EXPECT_FALSE(a->hu == c->hu);
    // Noise statistics in the air far from everything: std close to noise_hu.
    double s = 0, s2 = 0;
    int n = 0;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < a->dims[0]; ++i) {
            const double x = a->at(i, j, a->dims[2] - 1) - o.hu.air;
            s += x; s2 += x * x; ++n;
        }
    const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
    EXPECT_NEAR(mean, 0, 5);
    EXPECT_NEAR(sd, o.noise_hu, 6);
}

TEST(CbctPhantom, IsoSurfaceWithinAThirdOfAVoxel) {
    const auto anatomy = synthetic_tooth();
    const geo::CbctPhantomOptions o;
    auto v = geo::synthesize_cbct(anatomy, scan_to_ct(), o);
    ASSERT_TRUE(v) << v.error().message;
    const double h = o.voxel_mm;
    struct Ray { Eigen::Vector3d origin, dir; double threshold; };
    std::vector<Ray> rays;
    const double crown_t = 0.5 * (o.hu.enamel + o.hu.air);      // crown: enamel against air
    const double neck_t = 0.5 * (o.hu.dentin + o.hu.soft_tissue);  // neck: dentin against gingiva
    for (double phi : {0.0, 20.0, 35.0})
        for (double theta : {0.0, 90.0, 200.0, 300.0}) {
            const double p = phi * M_PI / 180, t = theta * M_PI / 180;
            rays.push_back({{0, 0, -2}, Eigen::Vector3d(std::sin(p) * std::cos(t), std::sin(p) * std::sin(t), std::cos(p)), crown_t});
        }
    for (double theta : {10.0, 135.0, 250.0}) {
        const double t = theta * M_PI / 180;
        rays.push_back({{0, 0, -1}, Eigen::Vector3d(std::cos(t), std::sin(t), 0), neck_t});
    }
    double worst = 0;
    for (const auto& r : rays) {
        const auto hit = ray_hit(anatomy.tooth, r.origin, r.dir);
        ASSERT_TRUE(hit);
        const auto cross = iso_crossing(*v, scan_to_ct(), r.origin, r.dir, *hit, r.threshold);
        ASSERT_TRUE(cross) << "no crossing along " << r.dir.transpose();
        worst = std::max(worst, std::abs(*cross - *hit));
        EXPECT_LT(std::abs(*cross - *hit), h / 3) << "ray " << r.dir.transpose() << " hit " << *hit << " iso " << *cross;
    }
    std::cout << "[accuracy] worst iso-surface offset " << worst << " mm = " << worst / h << " voxel\n";
}

TEST(CbctPhantom, BadInputIsAnError) {
    geo::MolarAnatomy empty;
    auto r = geo::synthesize_cbct(empty, Eigen::Isometry3d::Identity(), {});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    auto a = synthetic_tooth();
    geo::CbctPhantomOptions o;
    o.voxel_mm = 0;
    EXPECT_FALSE(geo::synthesize_cbct(a, Eigen::Isometry3d::Identity(), o));
    o.voxel_mm = 0.001;  // 10^10 voxels
    auto big = geo::synthesize_cbct(a, Eigen::Isometry3d::Identity(), o);
    ASSERT_FALSE(big);
    EXPECT_EQ(big.error().code, geo::ErrorCode::InvalidInput);
    Eigen::Isometry3d scale = Eigen::Isometry3d::Identity();
    scale.linear() *= 2.0;
    EXPECT_FALSE(geo::synthesize_cbct(a, scale, {}));
    auto open = synthetic_tooth();
    open.tooth.request_face_status();
    open.tooth.delete_face(*open.tooth.faces_begin());
    open.tooth.garbage_collection();
    EXPECT_FALSE(geo::synthesize_cbct(open, Eigen::Isometry3d::Identity(), {}));
    std::atomic<bool> cancel{true};
    geo::Progress progress;
    progress.cancel = &cancel;
    auto c = geo::synthesize_cbct(a, Eigen::Isometry3d::Identity(), {}, progress);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, geo::ErrorCode::Cancelled);
}

TEST(CbctPhantom, GeneratedMolarTiming) {
    auto molar = geo::make_molar(geo::molar_params_from_seed(1));
    ASSERT_TRUE(molar) << "make_molar failed: " << molar.error().message;
    const auto t0 = std::chrono::steady_clock::now();
    auto v = geo::synthesize_cbct(*molar, scan_to_ct(), {});
    const auto t1 = std::chrono::steady_clock::now();
    ASSERT_TRUE(v) << v.error().message;
    const double secs = std::chrono::duration<double>(t1 - t0).count();
    std::cout << "[timing] molar phantom " << v->dims[0] << "x" << v->dims[1] << "x" << v->dims[2] << " ("
              << molar->tooth.n_faces() << " tooth faces): " << secs << " s\n";
    // The long-axis point inside the crown is dentin or enamel, far above is air.
    const double crown = hu_at(*v, molar->axis_origin + 2.0 * molar->axis_direction);
    EXPECT_GT(crown, 1400);
    EXPECT_NEAR(hu_at(*v, molar->axis_origin + 12.0 * molar->axis_direction), -1000, 120);
}
