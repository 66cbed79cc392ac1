// The whole job on realistic teeth: the sample molar and a real lower first molar crown
// (../shared/data/sjtu_teethrecon, FDI 36), each with a simple full-crown preparation derived
// here (prep_fixture.h: occlusal reduction 2 mm, shoulder 1 mm, convergence 6°). The plan's time
// beside the published 17 min per molar; the simulated result against the design, with an
// ideal and with a perturbed robot.

#include <gtest/gtest.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>

#include "fixtures/fixtures.h"
#include "geometry/io/mesh_io.h"
#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/plan_laser_path.h"
#include "geometry/laser/prep_fixture.h"
#include "geometry/sample/molar.h"
#include "geometry/spatial/bvh.h"

namespace crownprep {
namespace {

using namespace geo;
using laser_fixture::PreparedTooth;
using laser_fixture::PrepShape;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The sample molar (seed 1) with its shoulder 0.4 mm above the highest point of the CEJ.
const PreparedTooth& sample_case() {
    static const PreparedTooth c = [] {
        auto anatomy = make_molar(molar_params_from_seed(1));
        EXPECT_TRUE(anatomy) << anatomy.error().message;
        const Axis axis{anatomy->axis_origin, anatomy->axis_direction};
        double cej_top = -1e9;
        for (const auto& p : anatomy->cej)
            cej_top = std::max(cej_top, (p - axis.origin).dot(axis.direction.normalized()));
        PrepShape s;
        s.shoulder_height_mm = cej_top + 0.4;
        return laser_fixture::make_prepared(anatomy->tooth, axis, s);
    }();
    return c;
}

struct JobFigures {
    LaserPath path;
    AblationMetrics ideal, noisy;
};

/// Plans and simulates (ideal and perturbed robot) a prepared tooth; prints the figures.
JobFigures run_job(const PreparedTooth& c, const char* name, double voxel_mm) {
    JobFigures out;
    const auto t0 = std::chrono::steady_clock::now();
    LaserPlanOptions po;
    if (std::getenv("LASER_ALL_DENTINE")) po.material.enamel_thickness_mm = 0.0;
    auto path = plan_laser_path(c.original, c.prepared, c.axis, {}, po);
    EXPECT_TRUE(path) << path.error().message;
    const double plan_s = seconds_since(t0);
    out.path = *path;
    const auto shared = std::make_shared<const LaserPath>(*path);
    const PathTotals& t = path->totals;
    const TrackProfile pe = track_profile(path->laser, path->material.enamel);
    const TrackProfile pd = track_profile(path->laser, path->material.dentine);
    std::printf(
        "%s: removal %.1f mm3 (unreachable %.3f), %zu layers, %llu passes; time %.1f min = marking "
        "%.1f + "
        "jumps %.1f (%llu) + layer changes %.1f min; %.0f m marked, %.2e pulses; pass depth enamel "
        "%.2f um, "
        "dentine %.2f um; planned in %.2f s\n",
        name, path->volume_mm3, path->unreachable_mm3, path->layers.size(),
        (unsigned long long)t.passes, t.time_s / 60, t.marking_time_s / 60, t.jump_time_s / 60,
        (unsigned long long)t.jumps, t.layer_change_time_s / 60, t.length_mm / 1000,
        double(t.pulses), pe.pass_depth_mm * 1000, pd.pass_depth_mm * 1000, plan_s);
    for (int noisy = 0; noisy < 2; ++noisy) {
        AblationOptions o;
        o.voxel_mm = voxel_mm;
        if (noisy) o.noise = RobotNoise{};
        const auto t1 = std::chrono::steady_clock::now();
        auto sim = AblationSimulator::create(c.original, shared, o);
        EXPECT_TRUE(sim) << sim.error().message;
        if (const char* probe = std::getenv("LASER_PROBE"); probe && !noisy) {
            double px = 0, py = 0, pz = 0;
            std::sscanf(probe, "%lf,%lf,%lf", &px, &py, &pz);
            const Eigen::Vector3d w = c.axis.direction.normalized();
            const TriangleBvh bvh(c.prepared);
            auto hit = bvh.intersect(Eigen::Vector3d(px, py, pz) + 20 * w, -w);
            std::printf("probe floor %.4f\n", hit ? hit->point.z() : -99.0);
            for (int l = 0; l < int(path->layers.size()); ++l) {
                EXPECT_TRUE(sim->advance_layers(1));
                if (l % 3 && l < int(path->layers.size()) - 8) continue;
                std::printf("after layer %d (focus %.2f):", l,
                            path->layers[std::size_t(l)].focus.z());
                for (int d = -3; d <= 3; ++d) {
                    auto q =
                        sim->surface_along_beam(Eigen::Vector3d(px + 0.02 * d, py, pz) + 20 * w);
                    std::printf(" %.4f", q ? q->z() : -99.0);
                }
                std::printf("\n");
            }
        }
        EXPECT_TRUE(sim->run());
        const double sim_s = seconds_since(t1);
        auto m = sim->compare(c.prepared);
        EXPECT_TRUE(m) << m.error().message;
        (noisy ? out.noisy : out.ideal) = *m;
        if (const char* img = std::getenv("LASER_DEVIATION_PGM"); img && !noisy) {
            // Result minus design along the beam on a 20 um raster in the beam's frame: 128 on
            // the design, +-50 um to white / black; 255 where the design is absent.
            const TriangleBvh bvh(c.prepared);
            const Eigen::Vector3d w = c.axis.direction.normalized();
            Eigen::Vector3d u =
                (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
            u = (u - u.dot(w) * w).normalized();
            const Eigen::Vector3d v = w.cross(u);
            const int n = 700;
            std::string pix;
            for (int jy = 0; jy < n; ++jy)
                for (int ix = 0; ix < n; ++ix) {
                    const Eigen::Vector3d q0 =
                        c.axis.origin + (-7 + 0.02 * ix) * u + (-7 + 0.02 * jy) * v + 20 * w;
                    auto q = sim->surface_along_beam(q0);
                    auto hit = bvh.intersect(q0, -w);
                    int val = 0;
                    if (q && hit)
                        val = std::clamp(int(128 + (q->dot(w) - hit->point.dot(w)) / 0.050 * 127),
                                         0, 255);
                    else if (q)
                        val = 255;
                    pix.push_back(char(val));
                }
            FILE* fp = std::fopen(img, "wb");
            std::fprintf(fp, "P5 %d %d 255\n", n, n);
            std::fwrite(pix.data(), 1, pix.size(), fp);
            std::fclose(fp);
        }
        std::printf(
            "  %s robot (voxel %.0f um): removed %.1f of %.1f mm3; residual %.3f mm3, max %.1f um "
            "at (%.2f, "
            "%.2f, %.2f), on the outer surface %.1f um; over-ablation %.4f mm3, max %.2f um at "
            "(%.2f, %.2f, "
            "%.2f); simulated in %.2f s, %.0f MB\n",
            noisy ? "perturbed" : "ideal", voxel_mm * 1000, m->removed_mm3, m->design_removal_mm3,
            m->residual.volume_mm3, m->residual.max_mm * 1000, m->residual.where.x(),
            m->residual.where.y(), m->residual.where.z(), m->edge_residual.max_mm * 1000,
            m->over_ablation.volume_mm3, m->over_ablation.max_mm * 1000, m->over_ablation.where.x(),
            m->over_ablation.where.y(), m->over_ablation.where.z(), sim_s,
            sim->memory_bytes() / 1e6);
    }
    return out;
}

void expect_within_tolerances(const JobFigures& r) {
    const TrackProfile pd = track_profile(r.path.laser, r.path.material.dentine);
    EXPECT_LE(r.ideal.residual.max_mm, r.path.laser.layer_step_mm);
    EXPECT_LE(r.ideal.over_ablation.max_mm, pd.pass_depth_mm);
    EXPECT_LT(r.ideal.residual.volume_mm3, 0.02 * r.ideal.design_removal_mm3);
    // The perturbed robot (0.05 mm, 0.1 mm) does visibly worse.
    EXPECT_GT(r.noisy.over_ablation.max_mm, 2 * r.ideal.over_ablation.max_mm);
    EXPECT_GT(r.noisy.over_ablation.volume_mm3, 2 * r.ideal.over_ablation.volume_mm3);
    EXPECT_GT(r.noisy.residual.max_mm, r.ideal.residual.max_mm);
}

TEST(LaserMolar, SampleMolarJobBesideThePublished17Minutes) {
    const PreparedTooth& c = sample_case();
    const JobFigures r =
        run_job(c, "sample molar",
                std::getenv("LASER_VOXEL") ? std::atof(std::getenv("LASER_VOXEL")) : 0.02);
    EXPECT_NEAR(r.path.volume_mm3, c.design_removal_mm3, 0.03 * c.design_removal_mm3);
    EXPECT_LT(r.path.unreachable_mm3, 0.01 * r.path.volume_mm3);
    // The published system prepared a molar in about 17 min (Yuan et al. 2016); with their
    // laser's 30 W and the fs-derived ablation constants the estimate lands in the same range.
    EXPECT_GT(r.path.totals.time_s, 8 * 60.0);
    EXPECT_LT(r.path.totals.time_s, 40 * 60.0);
    expect_within_tolerances(r);
}

TEST(LaserMolar, RealCrownFdi36) {
    const auto file = fixtures::shared_data("sjtu_teethrecon/per_tooth/Ref_Mesh_Tag=0_FDI=36.obj");
    if (!std::filesystem::exists(file))
        GTEST_SKIP() << "no " << file << " (../shared/data is absent)";
    auto crown = read_mesh(file);
    ASSERT_TRUE(crown) << crown.error().message;
    // +y is occlusal; the axis through the crown's centre.
    const BoundingBox box = bounding_box(*crown);
    const Axis axis{box.center(), Eigen::Vector3d::UnitY()};
    const auto [lo, hi] = laser_fixture::axial_extent(*crown, axis);
    PrepShape s;
    s.shoulder_height_mm = lo + 0.35 * (hi - lo);
    s.stump_mm = std::min(1.5, 0.3 * (hi - lo));
    const PreparedTooth c = laser_fixture::make_prepared(*crown, axis, s);
    std::printf(
        "FDI 36 crown: %zu faces, height %.2f mm, shoulder at %.2f mm above its lowest point\n",
        std::size_t(crown->n_faces()), hi - lo, s.shoulder_height_mm - lo);
    const JobFigures r = run_job(c, "FDI 36 crown", 0.02);
    expect_within_tolerances(r);
}

}  // namespace
}  // namespace crownprep
