#include "geometry/volume/segmentation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/core/mesh_info.h"
#include "geometry/sample/sample_frames.h"
#include "geometry/sample/cbct_phantom.h"
#include "geometry/sample/molar.h"
#include "geometry/sample/molar_random.h"
#include "geometry/spatial/bvh.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace crownprep::geo {
namespace {

/// A volume of HU = clamp(1200 - 2000 * sdf(x), 40, 1700): the 1200 HU iso-surface is exactly
/// sdf = 0, dentin-like inside, pulp/PDL-like outside. 0.25 mm voxels, slightly rotated.
Volume sdf_volume(const std::function<double(const Eigen::Vector3d&)>& sdf, int n = 56) {
    VoxelGrid g;
    g.dims = {n, n, n};
    g.spacing_mm = Eigen::Vector3d::Constant(0.25);
    g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
    g.origin_mm = -(g.direction * Eigen::Vector3d::Constant(0.25 * (n - 1) / 2.0));  // centred at 0
    auto v = make_volume(g, 0);
    EXPECT_TRUE(v);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const double d = sdf(g.voxel_to_patient(Eigen::Vector3d(i, j, k)));
                v->at(i, j, k) =
                    std::int16_t(std::lround(std::clamp(1200.0 - 2000.0 * d, 40.0, 1700.0)));
            }
    return std::move(*v);
}

double sphere_volume(double r) {
    return 4.0 / 3.0 * M_PI * r * r * r;
}

/// The analytic volumes above put the exact surface at 1200 HU: segment them there.
SegmentationOptions analytic() {
    SegmentationOptions o;
    o.iso_hu = 1200.0;
    return o;
}

TEST(SegmentTooth, SphereIsClosedWithTheRightVolume) {
    const Volume vol = sdf_volume([](const Eigen::Vector3d& p) { return p.norm() - 4.0; });
    Report rep;
    auto m = segment_tooth(vol, Eigen::Vector3d(0.5, 0.2, -0.3), analytic(), {}, &rep);
    ASSERT_TRUE(m) << m.error().message;
    const MeshInfo info = analyze_mesh(*m);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    EXPECT_EQ(info.nonmanifold_vertices, 0u);
    ASSERT_TRUE(info.volume_mm3);
    EXPECT_NEAR(*info.volume_mm3, sphere_volume(4.0), 0.01 * sphere_volume(4.0));
    double worst = 0;
    for (auto v : m->vertices())
        worst = std::max(worst, std::abs(to_eigen(m->point(v)).norm() - 4.0));
    EXPECT_LT(worst, 0.02);
}

TEST(SegmentTooth, OpeningSeparatesTwoSpheresJoinedByABridge) {
    // Two spheres of 3 mm, centres 7 mm apart, joined by a rod of radius 0.3 mm (2.4 voxels wide).
    const Eigen::Vector3d a(-3.5, 0, 0), b(3.5, 0, 0);
    auto sdf = [&](const Eigen::Vector3d& p) {
        const double rod = std::max(std::hypot(p.y(), p.z()) - 0.3, std::abs(p.x()) - 3.5);
        return std::min({(p - a).norm() - 3.0, (p - b).norm() - 3.0, rod});
    };
    const Volume vol = sdf_volume(sdf, 64);
    SegmentationOptions joined = analytic();  // one threshold, no opening
    joined.separation_hu = joined.iso_hu;
    joined.opening_radius_vox = 0;
    auto both = segment_tooth(vol, a, joined);
    ASSERT_TRUE(both) << both.error().message;
    EXPECT_GT(*analyze_mesh(*both).volume_mm3, 1.9 * sphere_volume(3.0));

    SegmentationOptions cut = analytic();
    cut.opening_radius_vox = 2;
    Report rep;
    auto one = segment_tooth(vol, a, cut, {}, &rep);
    ASSERT_TRUE(one) << one.error().message;
    const MeshInfo info = analyze_mesh(*one);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    EXPECT_NEAR(*info.volume_mm3, sphere_volume(3.0), 0.03 * sphere_volume(3.0));
    EXPECT_LT(bounding_box(*one).max.x(), 0.5);  // nothing of the other sphere
    EXPECT_FALSE(rep.empty());                   // the opening says what it removed
}

TEST(SegmentTooth, SeedOffTheToothIsAClearError) {
    const Volume vol = sdf_volume([](const Eigen::Vector3d& p) { return p.norm() - 2.0; });
    auto r = segment_tooth(vol, Eigen::Vector3d(5.5, 0, 0), analytic());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(r.error().message.find("is not on a tooth: nearest voxel above 1200 HU is 3.5"),
              std::string::npos)
        << r.error().message;

    auto outside = segment_tooth(vol, Eigen::Vector3d(100, 0, 0), analytic());
    ASSERT_FALSE(outside);
    EXPECT_EQ(outside.error().code, ErrorCode::InvalidInput);

    // Within seed_search_mm the seed snaps to the tooth, with a warning.
    Report rep;
    auto near = segment_tooth(vol, Eigen::Vector3d(3.0, 0, 0), analytic(), {}, &rep);
    ASSERT_TRUE(near) << near.error().message;
    ASSERT_FALSE(rep.empty());
    EXPECT_NE(rep.warnings[0].find("moved"), std::string::npos);

    SegmentationOptions bad = analytic();
    bad.connectivity = 7;
    EXPECT_EQ(segment_tooth(vol, Eigen::Vector3d::Zero(), bad).error().code,
              ErrorCode::InvalidInput);
}

TEST(SegmentTooth, PulpFilledOrKept) {
    // Hollow sphere: dentin shell between r = 2 and r = 4.5, pulp inside.
    auto sdf = [](const Eigen::Vector3d& p) { return std::max(p.norm() - 4.5, 2.0 - p.norm()); };
    const Volume vol = sdf_volume(sdf, 56);
    const Eigen::Vector3d seed(3.2, 0, 0);
    auto filled = segment_tooth(vol, seed, analytic());
    ASSERT_TRUE(filled) << filled.error().message;
    const MeshInfo f = analyze_mesh(*filled);
    EXPECT_TRUE(f.closed);
    EXPECT_EQ(f.components, 1u);
    EXPECT_NEAR(*f.volume_mm3, sphere_volume(4.5), 0.01 * sphere_volume(4.5));

    SegmentationOptions keep = analytic();
    keep.fill_pulp = false;
    Report rep;
    auto kept = segment_tooth(vol, seed, keep, {}, &rep);
    ASSERT_TRUE(kept) << kept.error().message;
    const MeshInfo k = analyze_mesh(*kept);
    EXPECT_TRUE(k.closed);
    EXPECT_EQ(k.components, 2u);
    const double shell = sphere_volume(4.5) - sphere_volume(2.0);
    EXPECT_NEAR(*k.volume_mm3, shell, 0.015 * shell);
}

TEST(SegmentTooth, SmoothingAndDecimationOptions) {
    const Volume vol = sdf_volume([](const Eigen::Vector3d& p) { return p.norm() - 4.0; });
    SegmentationOptions opt = analytic();
    opt.smooth_iterations = 5;
    opt.target_faces = 2000;
    auto m = segment_tooth(vol, Eigen::Vector3d::Zero(), opt);
    ASSERT_TRUE(m) << m.error().message;
    const MeshInfo info = analyze_mesh(*m);
    EXPECT_LE(info.faces, 2000u);
    EXPECT_TRUE(info.closed);
    EXPECT_NEAR(*info.volume_mm3, sphere_volume(4.0), 0.03 * sphere_volume(4.0));
}

TEST(LargestComponentSeed, PicksTheBiggerObject) {
    const Eigen::Vector3d a(-3.5, 0, 0), b(3.0, 0, 0);
    const Volume vol = sdf_volume(
        [&](const Eigen::Vector3d& p) {
            return std::min((p - a).norm() - 1.5, (p - b).norm() - 2.5);
        },
        64);
    auto s = largest_component_seed(vol, 1200.0);
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_LT((*s - b).norm(), 0.3);
    auto none = largest_component_seed(vol, 3000.0);
    ASSERT_FALSE(none);
    EXPECT_EQ(none.error().code, ErrorCode::NotFound);
}

/// A small tooth beside a much bigger bone block (0.25 mm voxels, one-voxel partial-volume
/// ramps): tooth = ball of radius 2.5 mm at (-4, 0, 0), dentin 1700 HU with a 2800 HU enamel cap
/// (the part above z = 0.8 mm); bone = 1400 HU box x in [0.5, 7.5], |y|, |z| < 7 (1372 mm³, about
/// 20 times the tooth); soft tissue 40 HU. `enamel` false: the tooth is all dentin.
Volume tooth_beside_bone(bool enamel) {
    VoxelGrid g;
    g.dims = {64, 64, 64};
    g.spacing_mm = Eigen::Vector3d::Constant(0.25);
    g.origin_mm = Eigen::Vector3d::Constant(-0.25 * 63 / 2.0);
    auto v = make_volume(g, 40);
    EXPECT_TRUE(v);
    const Eigen::Vector3d centre(-4.0, 0, 0);
    auto ramp = [](double sdf_mm) { return std::clamp(0.5 - sdf_mm / 0.25, 0.0, 1.0); };
    for (int k = 0; k < 64; ++k)
        for (int j = 0; j < 64; ++j)
            for (int i = 0; i < 64; ++i) {
                const Eigen::Vector3d p = g.voxel_to_patient(Eigen::Vector3d(i, j, k));
                const Eigen::Vector3d q =
                    (p - Eigen::Vector3d(4.0, 0, 0)).cwiseAbs() - Eigen::Vector3d(3.5, 7, 7);
                const double box = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
                const double ball = (p - centre).norm() - 2.5;
                const double inner = enamel && p.z() > 0.8 ? 2800.0 : 1700.0;
                double hu = 40.0 + (1400.0 - 40.0) * ramp(box);
                hu = hu + (inner - hu) * ramp(ball);
                v->at(i, j, k) = std::int16_t(std::lround(hu));
            }
    return std::move(*v);
}

TEST(AutomaticToothSeed, PrefersTheEnamelOverABiggerBone) {
    const Volume vol = tooth_beside_bone(true);
    const Eigen::Vector3d centre(-4.0, 0, 0);
    // The old default, the largest component above the iso value, lands in the bone.
    auto old_seed = largest_component_seed(vol, 1200.0);
    ASSERT_TRUE(old_seed) << old_seed.error().message;
    EXPECT_GT(old_seed->x(), 0.0) << "the bone is the largest component at 1200 HU";

    auto seed = automatic_tooth_seed(vol, 1200.0);
    ASSERT_TRUE(seed) << seed.error().message;
    EXPECT_TRUE(seed->from_enamel);
    EXPECT_EQ(seed->threshold_hu, 2000.0);
    EXPECT_LT((seed->position_mm - centre).norm(), 2.5);
    const Eigen::Vector3d ijk = vol.patient_to_voxel(seed->position_mm);
    EXPECT_GE(
        vol.at(int(std::lround(ijk.x())), int(std::lround(ijk.y())), int(std::lround(ijk.z()))),
        2000);
    // The enamel cap: the part of the 2.5 mm ball above z = 0.8 (a spherical cap), +- a voxel
    // shell.
    const double h = 2.5 - 0.8, cap = M_PI * h * h * (3 * 2.5 - h) / 3.0;
    EXPECT_NEAR(seed->component_mm3, cap, 0.35 * cap);

    auto tooth = segment_tooth(vol, seed->position_mm, {});
    ASSERT_TRUE(tooth) << tooth.error().message;
    EXPECT_NEAR(*analyze_mesh(*tooth).volume_mm3, sphere_volume(2.5), 0.08 * sphere_volume(2.5));
}

TEST(AutomaticToothSeed, FallsBackToTheIsoComponentWithoutEnamel) {
    const Volume vol = tooth_beside_bone(false);
    auto seed = automatic_tooth_seed(vol, 1200.0);
    ASSERT_TRUE(seed) << seed.error().message;
    EXPECT_FALSE(seed->from_enamel);  // the caller warns: it may be bone, as here
    EXPECT_EQ(seed->threshold_hu, 1200.0);
    EXPECT_GT(seed->position_mm.x(), 0.0);
    EXPECT_GT(seed->component_mm3, 1000.0);

    // A speck of enamel-bright voxels (noise, a calcification) below min_enamel_mm3 is not a crown.
    Volume speck = vol;
    speck.at(50, 32, 32) = 2500;
    auto s2 = automatic_tooth_seed(speck, 1200.0);
    ASSERT_TRUE(s2);
    EXPECT_FALSE(s2->from_enamel);

    // An iso value above the enamel threshold raises it: the seed is always above the iso value.
    auto high = automatic_tooth_seed(tooth_beside_bone(true), 2500.0);
    ASSERT_TRUE(high) << high.error().message;
    EXPECT_EQ(high->threshold_hu, 2500.0);

    AutoSeedOptions bad;
    bad.connectivity = 5;
    EXPECT_EQ(automatic_tooth_seed(vol, 1200.0, bad).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(automatic_tooth_seed(vol, std::nan(""), {}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(automatic_tooth_seed(vol, 3000.0).error().code, ErrorCode::NotFound);
}

// ---- The sample CBCT: reconstruction against the known tooth ----------------------------------

struct SampleCase {
    MolarAnatomy anatomy;
    Eigen::Isometry3d scan_to_ct = Eigen::Isometry3d::Identity();
    Volume cbct;
    TriMesh truth_ct;  ///< the true outer tooth surface in the CT frame
    Eigen::Vector3d seed_ct = Eigen::Vector3d::Zero();
    std::uint64_t seed = 1;  ///< of the anatomy, orientation and noise
};

const SampleCase& sample_case() {
    static const SampleCase c = [] {
        SampleCase s;
        auto a = make_molar(molar_params_from_seed(1));
        EXPECT_TRUE(a) << a.error().message;
        s.anatomy = std::move(*a);
        s.scan_to_ct.translate(Eigen::Vector3d(12.0, -30.0, 55.0));
        s.scan_to_ct.rotate(
            Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d(0.4, 1.0, -0.3).normalized()));
        auto v = synthesize_cbct(s.anatomy, s.scan_to_ct);
        EXPECT_TRUE(v) << v.error().message;
        s.cbct = std::move(*v);
        s.truth_ct = s.anatomy.tooth;
        for (auto vh : s.truth_ct.vertices())
            s.truth_ct.set_point(vh, to_point(s.scan_to_ct * to_eigen(s.truth_ct.point(vh))));
        s.seed_ct = s.scan_to_ct * (s.anatomy.axis_origin + 3.0 * s.anatomy.axis_direction);
        return s;
    }();
    return c;
}

struct SurfaceError {
    double mean_mm = 0, max_mm = 0;  ///< symmetric: both directions pooled / worst
    double mean_to_truth = 0, mean_from_truth = 0;
    double volume_rel = 0;  ///< (reconstructed - true) / true
};

SurfaceError surface_error(const TriMesh& recon, const TriMesh& truth) {
    const TriangleBvh to_truth(truth), to_recon(recon);
    SurfaceError e;
    double s1 = 0, s2 = 0;
    for (auto v : recon.vertices()) {
        const double d = to_truth.closest_point(to_eigen(recon.point(v)))->distance;
        s1 += d;
        e.max_mm = std::max(e.max_mm, d);
    }
    for (auto v : truth.vertices()) {
        const double d = to_recon.closest_point(to_eigen(truth.point(v)))->distance;
        s2 += d;
        e.max_mm = std::max(e.max_mm, d);
    }
    e.mean_to_truth = s1 / double(recon.n_vertices());
    e.mean_from_truth = s2 / double(truth.n_vertices());
    e.mean_mm = (s1 + s2) / double(recon.n_vertices() + truth.n_vertices());
    const double vt = *analyze_mesh(truth).volume_mm3, vr = *analyze_mesh(recon).volume_mm3;
    e.volume_rel = (vr - vt) / vt;
    return e;
}

TEST(SegmentTooth, SampleCbctMatchesTheTrueToothWithinAThirdOfAVoxel) {
    const SampleCase& s = sample_case();
    ASSERT_GT(s.cbct.num_voxels(), 0u);
    const auto t0 = std::chrono::steady_clock::now();
    Report rep;
    auto m = segment_tooth(s.cbct, s.seed_ct, {}, {}, &rep);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(m) << m.error().message;
    const MeshInfo info = analyze_mesh(*m);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    const SurfaceError e = surface_error(*m, s.truth_ct);
    std::printf(
        "[sample] %dx%dx%d voxels %.2f mm, %zu faces, %.3f s: mean %.4f mm (to truth %.4f, from "
        "truth "
        "%.4f), max %.3f mm, volume %+.2f %%\n",
        s.cbct.dims[0], s.cbct.dims[1], s.cbct.dims[2], s.cbct.spacing_mm.x(), info.faces, secs,
        e.mean_mm, e.mean_to_truth, e.mean_from_truth, e.max_mm, 100.0 * e.volume_rel);
    for (const auto& w : rep.warnings) std::printf("[sample] warning: %s\n", w.c_str());
    EXPECT_LT(e.mean_mm, 0.25 / 3.0);
    // The default 1000 HU sits near the partial-volume midpoint (~900 HU between dentin 1700 and
    // PDL 50): the volume comes out ~1.4 % small (1200 HU: ~5 %). With one threshold such isos
    // merge with the 1400 HU cortical bone (see DISABLED_SampleIsoSweep); the separation
    // threshold keeps them apart (AppSampleCasesStaySeparateFromTheBone).
    EXPECT_LT(std::abs(e.volume_rel), 0.03);
}

// ---- The app's sample cases: several anatomies and orientations -----------------------------

/// The CT-to-scan motion of `crownprep sample --seed N` (geometry/sample/sample_frames.h).
Eigen::Isometry3d app_sample_ct_to_scan(std::uint64_t seed) { return sample_ct_to_scan(seed); }

/// The CT frame's copy of a scan-frame mesh.
TriMesh to_ct(const TriMesh& scan_mesh, const Eigen::Isometry3d& scan_to_ct) {
    TriMesh m = scan_mesh;
    for (auto vh : m.vertices()) m.set_point(vh, to_point(scan_to_ct * to_eigen(m.point(vh))));
    return m;
}

/// The CBCT, true tooth and seed of `crownprep sample --seed N`: anatomy of the seed, its
/// orientation, noise seeded by it, seed point 3 mm up the axis (case.json's segmentation_seed).
SampleCase app_sample_case(std::uint64_t seed) {
    SampleCase s;
    s.seed = seed;
    auto a = make_molar(molar_params_from_seed(seed));
    EXPECT_TRUE(a) << a.error().message;
    s.anatomy = std::move(*a);
    s.scan_to_ct = app_sample_ct_to_scan(seed).inverse();
    CbctPhantomOptions cbct;
    cbct.seed = seed;
    auto v = synthesize_cbct(s.anatomy, s.scan_to_ct, cbct);
    EXPECT_TRUE(v) << v.error().message;
    s.cbct = std::move(*v);
    s.truth_ct = to_ct(s.anatomy.tooth, s.scan_to_ct);
    s.seed_ct = s.scan_to_ct * (s.anatomy.axis_origin + 3.0 * s.anatomy.axis_direction);
    return s;
}

/// Seeds 1..5 of app_sample_case, built once (the molars take most of the time).
const std::vector<SampleCase>& app_sample_cases() {
    static const std::vector<SampleCase> cases = [] {
        std::vector<SampleCase> c;
        for (std::uint64_t seed = 1; seed <= 5; ++seed) c.push_back(app_sample_case(seed));
        return c;
    }();
    return cases;
}

/// The cases of `seeds` (1..5) with a ligament of `pdl_width_mm` (the phantom's is 0.2 mm).
std::vector<SampleCase> with_ligament(double pdl_width_mm,
                                      const std::vector<std::uint64_t>& seeds) {
    std::vector<SampleCase> out;
    for (std::uint64_t seed : seeds) {
        SampleCase s = app_sample_cases()[seed - 1];
        CbctPhantomOptions cbct;
        cbct.seed = seed;
        cbct.pdl_width_mm = pdl_width_mm;
        auto v = synthesize_cbct(s.anatomy, s.scan_to_ct, cbct);
        EXPECT_TRUE(v) << v.error().message;
        s.cbct = std::move(*v);
        out.push_back(std::move(s));
    }
    return out;
}

/// What segment_and_measure found.
struct Measured {
    MeshInfo info;
    double volume_rel = 0;          ///< (reconstructed - true) / true
    std::optional<SurfaceError> e;  ///< when asked for (the distances take most of the time)
};

/// Segments `s` with `opt` and prints the figures, labelled `what`.
Measured segment_and_measure(const SampleCase& s, const SegmentationOptions& opt,
                             const std::string& what, bool distances = true) {
    const auto t0 = std::chrono::steady_clock::now();
    Report rep;
    auto m = segment_tooth(s.cbct, s.seed_ct, opt, {}, &rep);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Measured out;
    EXPECT_TRUE(m) << what << ": " << m.error().message;
    if (!m) return out;
    out.info = analyze_mesh(*m);
    const double truth_volume = *analyze_mesh(s.truth_ct).volume_mm3;
    out.volume_rel = (out.info.volume_mm3.value_or(0) - truth_volume) / truth_volume;
    std::printf("[%s] %zu faces, %.3f s: volume %+.2f %%", what.c_str(), out.info.faces, secs,
                100.0 * out.volume_rel);
    if (distances) {
        out.e = surface_error(*m, s.truth_ct);
        std::printf(", mean %.4f mm (to truth %.4f, from truth %.4f), max %.3f mm", out.e->mean_mm,
                    out.e->mean_to_truth, out.e->mean_from_truth, out.e->max_mm);
    }
    std::printf("\n");
    for (const auto& w : rep.warnings) std::printf("[%s] warning: %s\n", what.c_str(), w.c_str());
    return out;
}

// The phantom's ligament (0.2 mm) is thinner than a voxel (0.25 mm): where the voxel centres miss
// it, tooth and cortical bone (1400 HU) touch above 1200 HU. With one threshold, seed 5 merges
// with the bone (93k faces, +58 % volume) unless the opening cuts it off; the separation
// threshold must keep every seed apart by itself, and stay as accurate as before.
TEST(SegmentTooth, AppSampleCasesStaySeparateFromTheBone) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const SampleCase& s = app_sample_cases()[seed - 1];
        const std::string name = "app sample " + std::to_string(seed);
        const Measured d = segment_and_measure(s, {}, name);
        ASSERT_TRUE(d.e) << name;
        EXPECT_TRUE(d.info.closed) << name;
        EXPECT_EQ(d.info.components, 1u) << name;
        EXPECT_LT(std::abs(d.volume_rel), 0.06) << name;
        EXPECT_LT(d.e->mean_mm, 0.25 / 3.0) << name;
        EXPECT_LT(d.e->max_mm, 0.5) << name;  // a bone bridge sits millimetres away

        SegmentationOptions no_opening;
        no_opening.opening_radius_vox = 0;
        const Measured n = segment_and_measure(s, no_opening, name + ", no opening", false);
        EXPECT_LT(std::abs(n.volume_rel), 0.06) << name << ", no opening";

        // Now that bone cannot leak in, a lower iso value is safe and closer to the true surface
        // (the partial-volume midpoint between dentin and ligament is ~900 HU).
        SegmentationOptions low;
        low.iso_hu = 1000;
        const Measured l = segment_and_measure(s, low, name + ", iso 1000");
        ASSERT_TRUE(l.e) << name;
        EXPECT_LT(std::abs(l.volume_rel), 0.03) << name << ", iso 1000";
        EXPECT_LT(l.e->mean_mm, 0.04) << name << ", iso 1000";
        EXPECT_LT(l.e->max_mm, 0.5) << name << ", iso 1000";
    }
}

// Half the ligament (0.1 mm): one threshold merges the tooth with the bone (+50-70 % volume),
// even with the opening; the separation threshold keeps them apart. Three of the seeds, for time.
TEST(SegmentTooth, ThinLigamentStaysSeparateFromTheBone) {
    const std::vector<SampleCase> cases = with_ligament(0.1, {1, 3, 5});
    for (const SampleCase& s : cases) {
        const std::string name = "thin ligament " + std::to_string(s.seed);
        const Measured d = segment_and_measure(s, {}, name);
        ASSERT_TRUE(d.e) << name;
        EXPECT_TRUE(d.info.closed) << name;
        EXPECT_EQ(d.info.components, 1u) << name;
        EXPECT_LT(std::abs(d.volume_rel), 0.06) << name;
        EXPECT_LT(d.e->mean_mm, 0.25 / 3.0) << name;
        EXPECT_LT(d.e->max_mm, 0.6) << name;

        SegmentationOptions one_threshold;
        one_threshold.separation_hu = one_threshold.iso_hu;
        const Measured o = segment_and_measure(s, one_threshold, name + ", one threshold", false);
        EXPECT_GT(o.volume_rel, 0.2) << name << ": the phantom no longer tests the separation";
    }
}

// The sample tooth in thick bone: 2 mm cortical plates and a 0.3 mm ligament gap. At 1200 HU the
// bone is a bigger component than the tooth (but not connected to it), so the old default seed,
// the largest component above the iso value, segmented the bone; the enamel seed finds the tooth.
TEST(AutomaticToothSeed, SampleToothInThickBoneIsFoundWithoutASeed) {
    const SampleCase& s = sample_case();
    CbctPhantomOptions thick;
    thick.cortical_mm = 2.0;
    thick.pdl_width_mm = 0.3;
    auto cbct = synthesize_cbct(s.anatomy, s.scan_to_ct, thick);
    ASSERT_TRUE(cbct) << cbct.error().message;
    const double true_volume = *analyze_mesh(s.truth_ct).volume_mm3;

    auto old_seed = largest_component_seed(*cbct, 1200.0);
    ASSERT_TRUE(old_seed);
    auto bone = segment_tooth(*cbct, *old_seed, {});
    ASSERT_TRUE(bone) << bone.error().message;
    const double bone_volume = *analyze_mesh(*bone).volume_mm3;

    auto seed = automatic_tooth_seed(*cbct, 1200.0);
    ASSERT_TRUE(seed) << seed.error().message;
    EXPECT_TRUE(seed->from_enamel);
    auto tooth = segment_tooth(*cbct, seed->position_mm, {});
    ASSERT_TRUE(tooth) << tooth.error().message;
    const SurfaceError e = surface_error(*tooth, s.truth_ct);
    std::printf(
        "[thick bone] old seed: %.1f mm3 (true tooth %.1f); enamel seed (%.1f mm3 of enamel): mean "
        "%.4f "
        "mm, max %.3f mm, volume %+.2f %%\n",
        bone_volume, true_volume, seed->component_mm3, e.mean_mm, e.max_mm, 100.0 * e.volume_rel);
    EXPECT_GT(std::abs(bone_volume - true_volume), 0.2 * true_volume)
        << "the phantom no longer tests the case";
    EXPECT_LT(e.mean_mm, 0.25 / 3.0);
    EXPECT_LT(std::abs(e.volume_rel), 0.06);
}

// The experiment behind the default iso value; run with --gtest_also_run_disabled_tests.
TEST(SegmentTooth, DISABLED_SampleIsoSweep) {
    const SampleCase& s = sample_case();
    for (double iso : {800.0, 850.0, 900.0, 950.0, 1000.0, 1100.0, 1200.0, 1300.0}) {
        SegmentationOptions opt;
        opt.iso_hu = iso;
        for (int r : {1, 2}) {
            opt.opening_radius_vox = r;
            auto m = segment_tooth(s.cbct, s.seed_ct, opt);
            if (!m) {
                std::printf("[sweep] iso %.0f r %d: %s\n", iso, r, m.error().message.c_str());
                continue;
            }
            const SurfaceError e = surface_error(*m, s.truth_ct);
            std::printf(
                "[sweep] iso %.0f r %d: faces %zu mean %.4f (to %.4f from %.4f) max %.3f vol %+.2f "
                "%%\n",
                iso, r, m->n_faces(), e.mean_mm, e.mean_to_truth, e.mean_from_truth, e.max_mm,
                100 * e.volume_rel);
        }
    }
}

// The experiment behind the separation defaults; run with --gtest_also_run_disabled_tests.
TEST(SegmentTooth, DISABLED_AppSampleSeparationSweep) {
    struct Variant {
        const char* name;
        SegmentationOptions opt;
    };
    std::vector<Variant> variants;
    auto add = [&](const char* name, auto edit) {
        SegmentationOptions o;
        edit(o);
        variants.push_back({name, o});
    };
    add("one threshold", [](SegmentationOptions& o) { o.separation_hu = o.iso_hu; });
    add("one thr., no opening", [](SegmentationOptions& o) {
        o.separation_hu = o.iso_hu;
        o.opening_radius_vox = 0;
    });
    add("one thr., opening 2", [](SegmentationOptions& o) {
        o.separation_hu = o.iso_hu;
        o.opening_radius_vox = 2;
    });
    add("one thr., iso 1000", [](SegmentationOptions& o) {
        o.iso_hu = 1000;
        o.separation_hu = o.iso_hu;
    });
    add("defaults", [](SegmentationOptions&) {});
    add("no opening", [](SegmentationOptions& o) { o.opening_radius_vox = 0; });
    add("regrow 0", [](SegmentationOptions& o) { o.regrow_vox = 0; });
    add("regrow 2", [](SegmentationOptions& o) { o.regrow_vox = 2; });
    add("regrow 3", [](SegmentationOptions& o) { o.regrow_vox = 3; });
    add("separation 1450", [](SegmentationOptions& o) { o.separation_hu = 1450; });
    add("separation 1600", [](SegmentationOptions& o) { o.separation_hu = 1600; });
    add("iso 1100", [](SegmentationOptions& o) { o.iso_hu = 1100; });
    add("iso 1000", [](SegmentationOptions& o) { o.iso_hu = 1000; });
    add("iso 1000 regrow 2", [](SegmentationOptions& o) {
        o.iso_hu = 1000;
        o.regrow_vox = 2;
    });
    add("iso 900", [](SegmentationOptions& o) { o.iso_hu = 900; });
    const char* ligament = std::getenv("CROWNPREP_SWEEP_PDL_MM");  // e.g. 0.1; unset: the phantom's
    const std::vector<SampleCase> cases =
        ligament ? with_ligament(std::atof(ligament), {1, 2, 3, 4, 5}) : app_sample_cases();
    for (const Variant& v : variants) {
        double worst_mean = 0, worst_vol = 0, worst_max = 0;
        for (std::uint64_t seed = 1; seed <= 5; ++seed) {
            const SampleCase& s = cases[seed - 1];
            auto m = segment_tooth(s.cbct, s.seed_ct, v.opt);
            if (!m) {
                std::printf("[sweep] %-20s seed %d: %s\n", v.name, int(seed),
                            m.error().message.c_str());
                continue;
            }
            const SurfaceError e = surface_error(*m, s.truth_ct);
            std::printf(
                "[sweep] %-20s seed %d: faces %6zu mean %.4f (to %.4f from %.4f) max %.3f vol "
                "%+6.2f %%\n",
                v.name, int(seed), m->n_faces(), e.mean_mm, e.mean_to_truth, e.mean_from_truth,
                e.max_mm, 100 * e.volume_rel);
            worst_mean = std::max(worst_mean, e.mean_mm);
            worst_max = std::max(worst_max, e.max_mm);
            worst_vol = std::max(worst_vol, std::abs(e.volume_rel));
        }
        std::printf("[sweep] %-20s worst: mean %.4f max %.3f |vol| %.2f %%\n", v.name, worst_mean,
                    worst_max, 100 * worst_vol);
    }
}

}  // namespace
}  // namespace crownprep::geo
