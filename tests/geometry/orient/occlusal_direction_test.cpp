// The occlusal direction of scans in any frame: the sample scans (+z), the real SJTU lower arches
// and crowns (+y), molaR's tooth (+z), under rotations and flipped faces; degenerate surfaces.

#include "geometry/orient/occlusal_direction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fixtures/fixtures.h"
#include "geometry/io/mesh_io.h"
#include "geometry/registration/registration_test_shapes.h"
#include "geometry/sample/molar.h"

namespace crownprep::geo {
namespace {

using Eigen::Vector3d;
namespace fs = std::filesystem;

double angle_deg(const Vector3d& a, const Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

/// A deterministic rotation about a tilted axis (k = 0, 1, 2, ... gives different ones).
Eigen::Isometry3d some_rotation(int k) {
    const Vector3d axes[] = {{0.3, 1.0, -0.4}, {-1.0, 0.2, 0.5}, {0.1, -0.6, 1.0}, {1, 1, 1}};
    const double angles[] = {2.1, 1.3, -2.7, 0.8};
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(angles[k % 4], axes[k % 4].normalized()).toRotationMatrix();
    T.translation() = Vector3d(12.0 * k - 7.0, 3.5, -20.0 + 4.0 * k);
    return T;
}

TriMesh flipped_faces(const TriMesh& in) {
    MeshArrays a = to_arrays(in);
    for (auto& t : a.triangles) std::swap(t[1], t[2]);
    auto m = build_trimesh(a);
    EXPECT_TRUE(m);
    return std::move(*m);
}

/// The sample scans of a few seeds (make_molar + make_scan: ~2 s each), built once.
const std::vector<TriMesh>& sample_scans() {
    static const std::vector<TriMesh> scans = [] {
        std::vector<TriMesh> out;
        for (std::uint64_t seed : {1u, 5u, 9u}) {
            auto a = make_molar(molar_params_from_seed(seed));
            EXPECT_TRUE(a) << a.error().message;
            ScanOptions so;
            so.seed = seed;
            auto s = make_scan(*a, so);
            EXPECT_TRUE(s) << s.error().message;
            out.push_back(std::move(*s));
        }
        return out;
    }();
    return scans;
}

TEST(OcclusalDirection, SampleScansPointUpInAnyFrame) {
    double worst = 0.0;
    for (const TriMesh& scan : sample_scans()) {
        auto r = estimate_occlusal_direction(scan);
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_EQ(r->cue, OcclusalCue::OpenBase);
        EXPECT_GT(r->confidence, 0.9) << r->summary;
        worst = std::max(worst, angle_deg(r->direction, Vector3d::UnitZ()));
        // Any frame: rotated and moved, and with the faces flipped (the sign does not come from
        // the orientation), the same direction comes out in the new frame.
        for (int k = 0; k < 3; ++k) {
            const Eigen::Isometry3d T = some_rotation(k);
            const TriMesh moved = testshapes::transformed(k == 1 ? flipped_faces(scan) : scan, T);
            auto rk = estimate_occlusal_direction(moved);
            ASSERT_TRUE(rk) << rk.error().message;
            worst = std::max(worst, angle_deg(rk->direction, T.linear() * Vector3d::UnitZ()));
            EXPECT_GT(rk->confidence, 0.9);
        }
    }
    std::printf("[ occlusal ] sample scans (3 seeds x 4 frames): worst %.2f deg from +z\n", worst);
    // Measured 0.1-0.7 deg; the bound is 10 deg.
    EXPECT_LT(worst, 2.0);
}

TEST(OcclusalDirection, RealLowerArchesAreYUp) {
    for (const char* name : {"sjtu_teethrecon/arch/Ref_Lower_Mesh_Tag=0.obj",
                             "sjtu_teethrecon/arch/Ref_Lower_Mesh_Tag=1.obj"}) {
        const fs::path path = fixtures::shared_data(name);
        if (!fs::exists(path)) GTEST_SKIP() << "../shared/data is absent: " << path;
        auto mesh = read_mesh(path);
        ASSERT_TRUE(mesh) << mesh.error().message;
        auto r = estimate_occlusal_direction(*mesh);
        ASSERT_TRUE(r) << r.error().message;
        const double err = angle_deg(r->direction, Vector3d::UnitY());
        std::printf("[ occlusal ] %s: %.2f deg from +y (axis before the cusp tips %.2f deg), %s\n",
                    name, err, angle_deg(r->base_direction, Vector3d::UnitY()), r->summary.c_str());
        EXPECT_EQ(r->cue, OcclusalCue::ArchPlane);
        EXPECT_GE(r->components, 14u);
        EXPECT_TRUE(r->refined);
        EXPECT_LT(err, 2.0);  // measured 0.4 and 0.5 deg
        EXPECT_GE(r->confidence, kLowOcclusalConfidence);
        // in another frame
        const Eigen::Isometry3d T = some_rotation(3);
        auto rt = estimate_occlusal_direction(testshapes::transformed(*mesh, T));
        ASSERT_TRUE(rt) << rt.error().message;
        EXPECT_LT(angle_deg(rt->direction, T.linear() * Vector3d::UnitY()), 2.0);
    }
}

TEST(OcclusalDirection, MolaRToothIsZUp) {
    const fs::path path = fixtures::shared_data("molaR/molaR_Tooth.ply");
    if (!fs::exists(path)) GTEST_SKIP() << "../shared/data is absent: " << path;
    auto mesh = read_mesh(path);
    ASSERT_TRUE(mesh) << mesh.error().message;
    for (CuspRefinement refine : {CuspRefinement::ClosedOnly, CuspRefinement::Always}) {
        OcclusalOptions opt;
        opt.refinement = refine;
        auto r = estimate_occlusal_direction(*mesh, opt);
        ASSERT_TRUE(r) << r.error().message;
        const double err = angle_deg(r->direction, Vector3d::UnitZ());
        std::printf("[ occlusal ] molaR tooth (%s): %.1f deg from +z; %s\n",
                    refine == CuspRefinement::Always ? "cusp tips" : "opening", err,
                    r->summary.c_str());
        EXPECT_EQ(r->cue, OcclusalCue::OpenBase);
        EXPECT_GT(r->confidence, 0.9);
        // Its cervical opening is oblique: measured 15.8 deg by the opening, 10.8 by the tips.
        EXPECT_LT(err, refine == CuspRefinement::Always ? 13.0 : 18.0);
    }
}

// Single closed crowns cut out of the arch: the molars find their side by their cusps; a front
// tooth has no flat principal axis and says so. The truth (+y) is the arch's: each crown is
// inclined in the arch by up to ~25 deg, so the bound is loose. Never a confident wrong answer.
TEST(OcclusalDirection, SingleCrownsFindTheirCuspsOrSaySo) {
    const fs::path dir = fixtures::shared_data("sjtu_teethrecon/per_tooth");
    if (!fs::exists(dir)) GTEST_SKIP() << "../shared/data is absent: " << dir;
    int crowns = 0, found = 0, confident = 0;
    double worst_confident = 0.0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".obj") continue;
        auto mesh = read_mesh(entry.path());
        ASSERT_TRUE(mesh) << mesh.error().message;
        ++crowns;
        auto r = estimate_occlusal_direction(*mesh);
        const std::string name = entry.path().filename().string();
        const bool molar =
            name.find("FDI=36") != std::string::npos || name.find("FDI=46") != std::string::npos ||
            name.find("FDI=37") != std::string::npos || name.find("FDI=47") != std::string::npos;
        if (!r) {
            EXPECT_EQ(r.error().code, ErrorCode::NotFound) << name;
            EXPECT_FALSE(molar) << name << ": " << r.error().message;
            continue;
        }
        ++found;
        const double err = angle_deg(r->direction, Vector3d::UnitY());
        EXPECT_EQ(r->cue, OcclusalCue::CuspSide) << name;
        if (molar) {
            EXPECT_LT(err, 35.0) << name << ": " << r->summary;
        }
        if (r->confidence >= kLowOcclusalConfidence) {
            ++confident;
            worst_confident = std::max(worst_confident, err);
            EXPECT_LT(err, 35.0) << name << ": " << r->summary;
        }
    }
    std::printf(
        "[ occlusal ] %d single crowns: %d estimated, %d confident, worst confident %.1f "
        "deg from the arch's +y\n",
        crowns, found, confident, worst_confident);
    EXPECT_EQ(crowns, 28);
}

// ---- analytic and degenerate surfaces
// ------------------------------------------------------------

/// An open hemisphere dome of radius 5 mm over the xy plane, apex at +z.
TriMesh dome() {
    const TriMesh sphere = fixtures::icosphere(4, 5.0);
    return testshapes::keep_faces(sphere, [](const Vector3d& p) { return p.z() >= -1e-9; });
}

/// A flat square sheet of n x n quads in the z = 0 plane.
TriMesh flat_square(int n, double size_mm) {
    MeshArrays a;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            a.positions.emplace_back(size_mm * i / n, size_mm * j / n, 0.0);
    auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            a.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            a.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    auto m = build_trimesh(a);
    EXPECT_TRUE(m);
    return std::move(*m);
}

TEST(OcclusalDirection, AnOpenDomePointsToItsApex) {
    for (bool flip : {false, true}) {
        const Eigen::Isometry3d T = some_rotation(2);
        const TriMesh d = testshapes::transformed(flip ? flipped_faces(dome()) : dome(), T);
        auto r = estimate_occlusal_direction(d);
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_EQ(r->cue, OcclusalCue::OpenBase);
        EXPECT_LT(angle_deg(r->direction, T.linear() * Vector3d::UnitZ()), 1e-6);
        EXPECT_GT(r->confidence, 0.99) << r->summary;
        // The rim's centre: on the axis; a little above z = 0, where the kept faces' jagged
        // boundary runs.
        const Vector3d off = T.inverse() * r->base_point;
        EXPECT_LT(off.head<2>().norm(), 0.02);
        EXPECT_LT(std::abs(off.z()), 0.5);
    }
}

TEST(OcclusalDirection, AFlatSquareHasAnAxisButNoSide) {
    auto r = estimate_occlusal_direction(flat_square(10, 8.0));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(std::abs(r->direction.z()), 1.0, 1e-9);
    EXPECT_LT(r->confidence, 1e-9);
    EXPECT_NE(r->summary.find("low"), std::string::npos) << r->summary;
}

TEST(OcclusalDirection, ClosedShapesWithoutCuesAreNotFound) {
    for (const TriMesh& m : {fixtures::icosphere(3, 4.0), fixtures::cube(6.0)}) {
        auto r = estimate_occlusal_direction(m);
        ASSERT_FALSE(r) << r->summary;
        EXPECT_EQ(r.error().code, ErrorCode::NotFound);
        EXPECT_NE(r.error().message.find("set the occlusal direction by hand"), std::string::npos)
            << r.error().message;
    }
}

TEST(OcclusalDirection, InvalidInputIsAnError) {
    EXPECT_EQ(estimate_occlusal_direction(TriMesh{}).error().code, ErrorCode::InvalidInput);
    MeshArrays nan;
    nan.positions = {{0, 0, 0}, {1, 0, 0}, {0, std::nan(""), 0}};
    nan.triangles = {{0, 1, 2}};
    EXPECT_EQ(estimate_occlusal_direction(nan).error().code, ErrorCode::InvalidInput);
    MeshArrays out_of_range;
    out_of_range.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    out_of_range.triangles = {{0, 1, 7}};
    EXPECT_EQ(estimate_occlusal_direction(out_of_range).error().code, ErrorCode::InvalidInput);
    MeshArrays degenerate;
    degenerate.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    degenerate.triangles = {{0, 1, 2}};
    EXPECT_EQ(estimate_occlusal_direction(degenerate).error().code, ErrorCode::InvalidInput);
    OcclusalOptions bad;
    bad.cusp_radius_mm = 0.0;
    EXPECT_EQ(estimate_occlusal_direction(dome(), bad).error().code, ErrorCode::InvalidInput);
}

TEST(OcclusalDirection, TinyInputsDoNotCrash) {
    // One triangle: open, flat: an axis with confidence 0. A tetrahedron: closed, no cue.
    MeshArrays one;
    one.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    one.triangles = {{0, 1, 2}};
    auto r = estimate_occlusal_direction(one);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_LT(r->confidence, 1e-9);
    auto t = estimate_occlusal_direction(fixtures::tetrahedron());
    if (t) {
        EXPECT_LT(t->confidence, kLowOcclusalConfidence);
    } else {
        EXPECT_EQ(t.error().code, ErrorCode::NotFound);
    }
}

}  // namespace
}  // namespace crownprep::geo
