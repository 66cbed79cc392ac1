// The click-independent long axis on a real tooth: the micro-CT upper central incisor of
// ../shared/data/toothnroll (dentine and root body, open at the incisal edge where the enamel was
// removed, and its closed pulp canal). No true axis is known there; the canal's principal
// direction is the anatomical reference, and the axis must not depend on where one clicks.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>

#include "geometry/axis/long_axis_iterative.h"
#include "geometry/io/mesh_io.h"
#include "geometry/spatial/bvh.h"
#include "tests/fixtures/fixtures.h"

namespace crownprep::geo {
namespace {

double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)) * 180.0 /
           std::numbers::pi;
}

TEST(LongAxisReal, IncisorAxisFollowsTheCanalFromAnyIncisalClick) {
    const auto dentine_path = fixtures::shared_data("toothnroll/URI1_tooth_mesh2.ply");
    const auto pulp_path = fixtures::shared_data("toothnroll/URI1_tooth_mesh3.ply");
    if (!std::filesystem::exists(dentine_path) || !std::filesystem::exists(pulp_path))
        GTEST_SKIP() << "../shared/data/toothnroll absent";
    auto dentine = read_mesh(dentine_path);
    ASSERT_TRUE(dentine) << dentine.error().message;
    auto pulp = read_mesh_arrays(pulp_path);
    ASSERT_TRUE(pulp) << pulp.error().message;
    auto canal = fit_line(pulp->positions);
    ASSERT_TRUE(canal);
    // The incisal half: the half of the tooth along the canal whose end is wider (the crown; the
    // root narrows to its apex).
    const MeshArrays m = to_arrays(*dentine);
    Eigen::Vector3d d = canal->direction;
    double lo = 1e300, hi = -1e300;
    for (const auto& p : m.positions) {
        lo = std::min(lo, (p - canal->origin).dot(d));
        hi = std::max(hi, (p - canal->origin).dot(d));
    }
    auto mean_radius = [&](double h0, double h1) {
        double sum = 0.0;
        int n = 0;
        for (const auto& p : m.positions) {
            const Eigen::Vector3d q = p - canal->origin;
            const double h = q.dot(d);
            if (h > h0 && h < h1) sum += (q - h * d).norm(), ++n;
        }
        return n ? sum / n : 0.0;
    };
    if (mean_radius(lo, lo + 3.0) > mean_radius(hi - 3.0, hi))
        d = -d, std::swap(lo, hi), lo = -lo, hi = -hi;
    std::vector<Eigen::Vector3d> incisal;
    for (const auto& p : m.positions)
        if ((p - canal->origin).dot(d) > 0.5 * (lo + hi)) incisal.push_back(p);
    ASSERT_GT(incisal.size(), 100u);

    auto solver = IterativeLongAxis::create(*dentine);
    ASSERT_TRUE(solver) << solver.error().message;
    auto heat = HeatGeodesics::create(m);
    ASSERT_TRUE(heat);
    std::mt19937 rng(3);
    std::uniform_int_distribution<std::size_t> pick(0, incisal.size() - 1);
    std::vector<Eigen::Vector3d> axes;
    double worst = 0.0, paper_worst = 0.0;
    for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d o = incisal[pick(rng)];
        auto r = solver->solve(o);
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_TRUE(r->converged) << "origin " << o.transpose();
        auto paper = long_axis_from_geodesics(*heat, m, o);
        ASSERT_TRUE(paper);
        const double e = line_angle_deg(r->axis.direction, canal->direction);
        worst = std::max(worst, e);
        paper_worst = std::max(paper_worst, line_angle_deg(paper->direction, canal->direction));
        // The canal of this incisor bends a little; the crown-and-root axis stays within 3 deg
        // of its principal direction (measured 2.0 deg).
        EXPECT_LT(e, 3.0) << "origin " << o.transpose();
        axes.push_back(r->axis.direction);
    }
    double spread = 0.0;
    for (const auto& a : axes)
        for (const auto& b : axes) spread = std::max(spread, line_angle_deg(a, b));
    EXPECT_LT(spread, 0.3) << "the axis still depends on the click";
    std::printf(
        "[ axis, real incisor ] 5 incisal clicks: iterated up to %.2f deg from the canal, "
        "spread %.3f deg; the paper's single fit up to %.2f deg\n",
        worst, spread, paper_worst);
}

// A crown scan without its root (molaR's lower molar: open at the cervix): the line along the
// fitted axis does not leave the surface occlusally, so the origin stays at the last exit; the
// axis is still given (it was refused with "is the mesh closed?"), near the scan's +z. (From a
// cusp tip of this open scan the fits wander across the crown: closed teeth only, see above.)
TEST(LongAxisReal, AnOpenCrownScanStillGetsItsAxis) {
    const auto path = fixtures::shared_data("molaR/molaR_Tooth.ply");
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "../shared/data/molaR absent";
    auto crown = read_mesh(path);
    ASSERT_TRUE(crown) << crown.error().message;
    // A pick in the central fossa, as `crownprep axis` makes without --origin: the surface
    // point nearest the top of the vertical line through the crown's middle.
    const BoundingBox box = bounding_box(*crown);
    const Eigen::Vector3d above(box.center().x(), box.center().y(), box.max.z() + 1.0);
    const auto hit = TriangleBvh(*crown).intersect(above, -Eigen::Vector3d::UnitZ());
    ASSERT_TRUE(hit);
    const Eigen::Vector3d pick = hit->point;
    auto axis = long_axis_iterative(*crown, pick);
    ASSERT_TRUE(axis) << axis.error().message;
    Eigen::Vector3d d = axis->axis.direction.normalized();
    if (d.z() < 0) d = -d;
    const double off_z_deg = std::acos(std::clamp(d.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
    std::printf("[ molaR ] axis %.1f deg off +z, %d further fits\n", off_z_deg, axis->iterations);
    EXPECT_LT(off_z_deg, 20.0);  // measured 13.6 (the CLI's own pick: 2.6); a crown without root
    EXPECT_TRUE(axis->origin.allFinite());
}

}  // namespace
}  // namespace crownprep::geo
