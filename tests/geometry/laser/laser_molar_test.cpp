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
#include <optional>

#include "fixtures/fixtures.h"
#include "geometry/evaluate/preparation_evaluator.h"
#include "geometry/io/mesh_io.h"
#include "geometry/laser/ablation_evaluation.h"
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

/// The result against the design along the beam over the design's floors (faces within 30° of
/// facing the beam: the occlusal surface and the shoulder), on a 20 um raster across the beam:
/// the share of that area where the residual stands more than one layer step above the design
/// and where the cut goes deeper than one pass depth, and the 99th percentiles of both.
struct FloorShares {
    double area_mm2 = 0, residual_beyond = 0, over_beyond = 0, residual_p99_mm = 0, over_p99_mm = 0;
};

FloorShares floor_shares(const AblationSimulator& sim, const PreparedTooth& c, double layer_mm,
                         double pass_mm) {
    FloorShares out;
    const TriangleBvh bvh(c.prepared);
    const Eigen::Vector3d w = c.axis.direction.normalized();
    Eigen::Vector3d u =
        (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
    u = (u - u.dot(w) * w).normalized();
    const Eigen::Vector3d v = w.cross(u);
    const double pitch = 0.02;
    const int n = 800;
    std::vector<double> res, ovr;
    std::size_t count = 0, res_beyond = 0, ovr_beyond = 0;
    for (int jy = 0; jy < n; ++jy)
        for (int ix = 0; ix < n; ++ix) {
            const Eigen::Vector3d q0 =
                c.axis.origin + (-8 + pitch * ix) * u + (-8 + pitch * jy) * v + 20 * w;
            const auto hit = bvh.intersect(q0, -w);
            if (!hit) continue;
            const auto f = c.prepared.face_handle(int(hit->triangle));
            const auto fn = c.prepared.calc_face_normal(f);
            const Eigen::Vector3d nrm(fn[0], fn[1], fn[2]);
            if (nrm.normalized().dot(w) < std::cos(30 * std::numbers::pi / 180)) continue;
            const auto q = sim.surface_along_beam(q0);
            if (!q) continue;
            const double d = (*q - hit->point).dot(w);  // > 0: material left above the design
            ++count;
            res.push_back(std::max(0.0, d));
            ovr.push_back(std::max(0.0, -d));
            res_beyond += d > layer_mm;
            ovr_beyond += -d > pass_mm;
        }
    if (count == 0) return out;
    const auto p99 = [](std::vector<double>& x) {
        const std::size_t k = std::size_t(0.99 * double(x.size() - 1));
        std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(k), x.end());
        return x[k];
    };
    out.area_mm2 = double(count) * pitch * pitch;
    out.residual_beyond = double(res_beyond) / double(count);
    out.over_beyond = double(ovr_beyond) / double(count);
    out.residual_p99_mm = p99(res);
    out.over_p99_mm = p99(ovr);
    return out;
}

/// The three parameters' means as the evaluator measures them (mm, mm, degrees).
struct Measured {
    double occlusal_mm = 0, shoulder_mm = 0, convergence_deg = 0;
    bool ok = false;
    std::string error;  ///< why not, when not ok
};

/// The means of one evaluation, or why there is none.
Measured measured(const Result<Evaluation>& ev) {
    if (!ev) return {0, 0, 0, false, ev.error().message};
    return {ev->occlusal_reduction.summary.mean,
            ev->shoulder_width.summary.mean,
            ev->convergence.summary.mean * 180.0 / std::numbers::pi,
            true,
            {}};
}

struct JobFigures {
    LaserPath path;
    AblationMetrics ideal, noisy;
    FloorShares ideal_floor, noisy_floor;
    Measured design, ideal_measured, noisy_measured;  ///< the design's and the results'
};

/// Plans and simulates (ideal and perturbed robot) a prepared tooth; prints the figures.
JobFigures run_job(const PreparedTooth& c, const char* name, double voxel_mm) {
    JobFigures out;
    const auto t0 = std::chrono::steady_clock::now();
    auto path = plan_laser_path(c.original, c.prepared, c.axis);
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
    // Beside the published 17 min (Yuan et al. 2016): the removal rate per tissue at our fluence
    // (300 uJ in a 38 um spot: 53 J/cm² peak, ~7x the optimum of Chen et al. 2015, where the log
    // law gives only ~55 % of the optimum's mm³/J) against the rate at the optimum fluence with
    // the same 30 W, and the job's own effective rate (volume / marking time).
    const double h = line_spacing_mm(path->laser), v = path->laser.scan_speed_mm_s;
    const double rate_e = pe.pass_depth_mm * h * v, rate_d = pd.pass_depth_mm * h * v;
    const double power = path->laser.average_power_w;
    const double effective = path->volume_mm3 / t.marking_time_s;
    const double at_optimum_s = t.marking_time_s * 0.5 *
                                (pe.efficiency_mm3_per_j / 0.009 + pd.efficiency_mm3_per_j / 0.020);
    std::printf(
        "  beside 17 min: enamel %.4f mm3/J (%.3f mm3/s; optimum 0.009, %.2f mm3/s), dentine "
        "%.4f mm3/J (%.3f mm3/s; optimum 0.020, %.2f mm3/s); job %.3f mm3/s over the marking; "
        "at the optimum fluence the marking would take ~%.1f min, the job ~%.1f min; jumps %.1f "
        "min of which delays %.1f (%.0f us each)\n",
        pe.efficiency_mm3_per_j, rate_e, 0.009 * power, pd.efficiency_mm3_per_j, rate_d,
        0.020 * power, effective, at_optimum_s / 60,
        (at_optimum_s + t.jump_time_s + t.layer_change_time_s) / 60, t.jump_time_s / 60,
        double(t.jumps) * path->laser.jump_delay_s / 60, path->laser.jump_delay_s * 1e6);
    // The marking is not wasteful: its rate lies between the enamel's and the dentine's.
    EXPECT_GT(effective, 0.9 * rate_e);
    EXPECT_LT(effective, rate_d);
    EvaluateOptions eo;
    eo.axis = c.axis;
    eo.threads = 2;
    eo.compute_maps = false;
    out.design = measured(evaluate_preparation(c.original, c.prepared, eo));
    for (int noisy = 0; noisy < 2; ++noisy) {
        AblationOptions o;
        o.voxel_mm = voxel_mm;
        if (noisy) o.noise = RobotNoise{};
        const auto t1 = std::chrono::steady_clock::now();
        auto sim = AblationSimulator::create(c.original, shared, o);
        EXPECT_TRUE(sim) << sim.error().message;
        auto before = sim->surface();  // the tooth on the simulator's lattice, before any pass
        EXPECT_TRUE(sim->run());
        const double sim_s = seconds_since(t1);
        {
            auto after = sim->surface();
            auto after_mesh = build_trimesh(*after);
            EXPECT_TRUE(before && after_mesh);
            const Measured r =
                measured(evaluate_ablation_result(*before, *after_mesh, sim->mesh_voxel_mm(), eo));
            (noisy ? out.noisy_measured : out.ideal_measured) = r;
            if (!r.ok)
                std::printf("  %s robot, the result not measured: %s\n",
                            noisy ? "perturbed" : "ideal", r.error.c_str());
            else
                std::printf(
                    "  %s robot, the result measured: occlusal %.3f mm, shoulder %.3f mm, "
                    "convergence "
                    "%.2f deg; the design measured: %.3f / %.3f / %.2f\n",
                    noisy ? "perturbed" : "ideal", r.occlusal_mm, r.shoulder_mm, r.convergence_deg,
                    out.design.occlusal_mm, out.design.shoulder_mm, out.design.convergence_deg);
        }
        auto m = sim->compare(c.prepared);
        EXPECT_TRUE(m) << m.error().message;
        (noisy ? out.noisy : out.ideal) = *m;
        const FloorShares fs = floor_shares(*sim, c, path->laser.layer_step_mm, pd.pass_depth_mm);
        (noisy ? out.noisy_floor : out.ideal_floor) = fs;
        std::printf(
            "  %s robot on the floors (%.1f mm2 facing the beam within 30 deg): residual above "
            "one layer on %.3f %%, 99th percentile %.1f um; cut deeper than one dentine pass on "
            "%.3f %%, 99th percentile %.1f um\n",
            noisy ? "perturbed" : "ideal", fs.area_mm2, 100 * fs.residual_beyond,
            fs.residual_p99_mm * 1000, 100 * fs.over_beyond, fs.over_p99_mm * 1000);
        // The simulator's own floor figures (its columns along the beam, the design's slope from
        // neighbouring columns) agree with this independent raster (rays along the axis, the
        // design's face normals).
        const FloorDeviation& lf = m->floors;
        std::printf(
            "  %s robot, the simulator's floor figures: %.1f mm2; residual beyond %.2f mm on %.3f "
            "%%, p99 %.1f um; cut beyond %.2f um on %.3f %%, p99 %.1f um\n",
            noisy ? "perturbed" : "ideal", lf.area_mm2, lf.residual_tolerance_mm,
            100 * lf.residual_beyond, lf.residual_p99_mm * 1000, lf.over_tolerance_mm * 1000,
            100 * lf.over_beyond, lf.over_p99_mm * 1000);
        EXPECT_NEAR(lf.residual_tolerance_mm, path->laser.layer_step_mm, 1e-12);
        EXPECT_NEAR(lf.over_tolerance_mm, pd.pass_depth_mm, 1e-12);
        EXPECT_NEAR(lf.area_mm2, fs.area_mm2, 0.1 * fs.area_mm2);
        EXPECT_NEAR(lf.residual_beyond, fs.residual_beyond,
                    std::max(0.003, 0.5 * fs.residual_beyond));
        EXPECT_NEAR(lf.over_beyond, fs.over_beyond, std::max(0.003, 0.5 * fs.over_beyond));
        EXPECT_NEAR(lf.residual_p99_mm, fs.residual_p99_mm,
                    std::max(0.01, 0.3 * fs.residual_p99_mm));
        EXPECT_NEAR(lf.over_p99_mm, fs.over_p99_mm, std::max(0.005, 0.3 * fs.over_p99_mm));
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

/// What the simulated job achieves on a real tooth shape (regression guards at the measured
/// levels, ~1.5x): the analytic cases meet the targets (residual <= one layer step,
/// over-ablation <= one pass depth, laser_ablation_test.cpp); on a molar two effects keep it
/// from them. Where a layer crosses the dentine-enamel junction, neighbouring columns need 4 and
/// 9 um a pass, a 2.8-column-wide groove cannot give them different depths, and the dentine side
/// runs ahead (with the enamel/dentine split switched off the molar's over-ablation max drops
/// from 0.12 to 0.03 mm); and a column that lags its neighbours by a layer (the smoothed need
/// where the floor is far cannot single it out) reaches the floor's last layers next to columns
/// already finished, whose one-pass cap (a groove's flank cuts ~45 % of a pass one column away)
/// leaves it: measured residual max 0.19 / 0.24 mm (sample molar / FDI 36), on the shoulder's
/// floor 0.1-0.2 mm above it, within 0.3 mm of the wall's foot. (Under a bulge with no design
/// below, the last skin used to stay too, up to 0.52 mm: a column that ran out of material
/// capped its neighbours as if a design lay under it; fixed.)
void expect_within_tolerances(const JobFigures& r) {
    const double removal = r.ideal.design_removal_mm3;
    EXPECT_LT(r.ideal.residual.max_mm, 0.35);
    EXPECT_LT(r.ideal.edge_residual.max_mm, 0.3);
    EXPECT_LT(r.ideal.residual.volume_mm3, 0.01 * removal);
    EXPECT_LT(r.ideal.over_ablation.max_mm, 0.2);
    EXPECT_LT(r.ideal.over_ablation.volume_mm3, 5e-4 * removal);
    EXPECT_GT(r.ideal.removed_mm3, 0.98 * removal);
    // The perturbed robot (0.05 mm laterally, 0.1 mm in focus, per layer) does visibly worse.
    EXPECT_GT(r.noisy.over_ablation.max_mm, 2 * r.ideal.over_ablation.max_mm);
    EXPECT_GT(r.noisy.over_ablation.volume_mm3, 20 * r.ideal.over_ablation.volume_mm3);
    EXPECT_GT(r.noisy.residual.volume_mm3, r.ideal.residual.volume_mm3);
    // The maxima are single spots: over the floors (occlusal surface and shoulder) the issue's
    // targets hold on 99 % of the area (measured: residual beyond one layer on 0.5 % / 0.2 %,
    // cut beyond one pass on 0.3 % / 0.1 %, sample molar / FDI 36), and the noisy robot misses
    // them on far more.
    const TrackProfile pd = track_profile(r.path.laser, r.path.material.dentine);
    EXPECT_GT(r.ideal_floor.area_mm2, 20.0);
    EXPECT_LT(r.ideal_floor.residual_beyond, 0.01);
    EXPECT_LT(r.ideal_floor.over_beyond, 0.01);
    EXPECT_LE(r.ideal_floor.residual_p99_mm, r.path.laser.layer_step_mm);
    EXPECT_LE(r.ideal_floor.over_p99_mm, pd.pass_depth_mm);
    EXPECT_GT(r.noisy_floor.over_beyond, 10 * r.ideal_floor.over_beyond);
    EXPECT_GT(r.noisy_floor.residual_beyond, 5 * r.ideal_floor.residual_beyond);
    EXPECT_LT(r.ideal.floors.residual_beyond, 0.01);
    EXPECT_LT(r.ideal.floors.over_beyond, 0.01);
    EXPECT_GT(r.noisy.floors.over_beyond, 10 * r.ideal.floors.over_beyond);
    // The ideal robot's result, measured like any preparation by the evaluator, is the design:
    // each parameter's mean within 0.05 mm / 1 degree of the design's own measurement. (Where
    // the evaluator cannot measure the design itself, a crown without its root, nor the result.)
    if (!r.design.ok) {
        std::printf("  the design is not measurable here: %s\n", r.design.error.c_str());
        return;
    }
    ASSERT_TRUE(r.ideal_measured.ok) << r.ideal_measured.error;
    ASSERT_TRUE(r.noisy_measured.ok) << r.noisy_measured.error;
    EXPECT_NEAR(r.ideal_measured.occlusal_mm, r.design.occlusal_mm, 0.05);
    EXPECT_NEAR(r.ideal_measured.shoulder_mm, r.design.shoulder_mm, 0.05);
    EXPECT_NEAR(r.ideal_measured.convergence_deg, r.design.convergence_deg, 1.0);
}

TEST(LaserMolar, SampleMolarJobBesideThePublished17Minutes) {
    const PreparedTooth& c = sample_case();
    const JobFigures r = run_job(c, "sample molar", 0.02);
    EXPECT_NEAR(r.path.volume_mm3, c.design_removal_mm3, 0.03 * c.design_removal_mm3);
    EXPECT_LT(r.path.unreachable_mm3, 0.01 * r.path.volume_mm3);
    // The published system prepared a molar in about 17 min (Yuan et al. 2016); ours is ~2x
    // that: at 300 uJ in a 38 um spot the fluence is ~7x the optimum of the fs-derived
    // constants, which gives ~55 % of the optimum's mm³/J (at the optimum fluence the same job
    // would take ~21 min), plus ~5 min of jumps (settling delays of 100 us, assumed), and the
    // published volume is not known (their preparation may remove less).
    EXPECT_GT(r.path.totals.time_s, 8 * 60.0);
    EXPECT_LT(r.path.totals.time_s, 40 * 60.0);
    EXPECT_TRUE(r.design.ok) << r.design.error;  // the sample has its roots: measurable
    expect_within_tolerances(r);
}

/// Plans `c` with `po` (default laser) and simulates the ideal robot at 20 um: the path and the
/// result against the design, or the first error.
Result<std::pair<LaserPath, AblationMetrics>> plan_and_simulate(const PreparedTooth& c,
                                                                const LaserPlanOptions& po) {
    auto path = plan_laser_path(c.original, c.prepared, c.axis, LaserParameters{}, po);
    if (!path) return path.error();
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto sim = AblationSimulator::create(c.original, std::make_shared<const LaserPath>(*path), o);
    if (!sim) return sim.error();
    if (auto ok = sim->run(); !ok) return ok.error();
    auto m = sim->compare(c.prepared);
    if (!m) return m.error();
    return std::pair{std::move(*path), *m};
}

// A tooth without enamel (enamel_thickness_mm 0, no enamel mesh): all dentine, in the planner and
// in the simulator. The planner counts the passes of columns with no design below (a bulge's
// overhang) as enamel where enamel exists, as a margin for a simulator column meeting more of it;
// with none anywhere that doubled their dose, and the grooves racing down beside the bulge's
// last floored columns left those 0.9 mm high (measured here: residual max 0.875 mm before,
// 0.150 after, the job 24.2 min before and 18.2 after; over-ablation max 26 / 25 um).
TEST(LaserMolar, AllDentineToothGetsNoEnamelMargin) {
    const PreparedTooth& c = sample_case();
    LaserPlanOptions po;
    po.material.enamel_thickness_mm = 0.0;
    auto job = plan_and_simulate(c, po);
    ASSERT_TRUE(job) << job.error().message;
    const auto& [path, m] = *job;
    ASSERT_EQ(path.material.enamel_thickness_mm, 0.0);
    std::printf(
        "  all dentine: job %.1f min; residual max %.1f um, %.3f mm3; over-ablation max %.1f um; "
        "floors: residual beyond %.2f %%, over-cut beyond %.2f %%\n",
        path.totals.time_s / 60, m.residual.max_mm * 1000, m.residual.volume_mm3,
        m.over_ablation.max_mm * 1000, 100 * m.floors.residual_beyond, 100 * m.floors.over_beyond);
    EXPECT_LT(m.residual.max_mm, 0.3);
    EXPECT_LT(m.residual.volume_mm3, 0.01 * m.design_removal_mm3);
    EXPECT_LT(m.over_ablation.max_mm, 0.05);
    EXPECT_LT(m.floors.residual_beyond, 0.01);
    EXPECT_LT(m.floors.over_beyond, 0.01);
}

// The junction guard (LaserPlanOptions::junction_guard_cells) on the sample molar with its fixed
// enamel shell: the dentine side of the junction no longer runs ahead into the design, at the
// price of enamel left where the junction crosses the floors (measured, unguarded as
// SampleMolarJobBesideThePublished17Minutes -> guarded: over-ablation max 0.110 -> 0.025 mm,
// 0.0074 -> 0.0034 mm3; residual max 0.19 -> 0.32 mm, 1.9 -> 3.1 mm3; floors with residual
// beyond a layer 0.4 -> 5.8 %, cut beyond a pass 0.25 -> 0.06 %).
/// The sample molar's job with the junction guard of 2 columns, simulated (planned once for the
/// tests below).
const Result<std::pair<LaserPath, AblationMetrics>>& guarded_sample_job() {
    static const auto job = [] {
        LaserPlanOptions po;
        po.junction_guard_cells = 2;
        return plan_and_simulate(sample_case(), po);
    }();
    return job;
}

TEST(LaserMolar, JunctionGuardStopsTheDentineRunningAhead) {
    const auto& job = guarded_sample_job();
    ASSERT_TRUE(job) << job.error().message;
    const auto& [path, m] = *job;
    const double pass_d = track_profile(path.laser, path.material.dentine).pass_depth_mm;
    std::printf(
        "  junction guard: job %.1f min; over-ablation max %.1f um (a dentine pass %.2f um), "
        "%.4f mm3; residual max %.1f um, %.3f mm3; floors: residual beyond %.2f %%, over-cut "
        "beyond %.2f %%\n",
        path.totals.time_s / 60, m.over_ablation.max_mm * 1000, pass_d * 1000,
        m.over_ablation.volume_mm3, m.residual.max_mm * 1000, m.residual.volume_mm3,
        100 * m.floors.residual_beyond, 100 * m.floors.over_beyond);
    EXPECT_LT(m.over_ablation.max_mm, 0.05);
    EXPECT_LT(m.floors.over_beyond, 0.003);
    EXPECT_LT(m.residual.volume_mm3, 0.02 * m.design_removal_mm3);
    EXPECT_GT(m.removed_mm3, 0.97 * m.design_removal_mm3);
}

// Scan and finish (append_finishing_jobs) on the same guarded job: two jobs planned from the
// simulated result take off most of what the guard left, and the over-cut stays a fraction of the
// unguarded job's (measured: guarded alone residual 3.12 mm3, max 0.32 mm, floors beyond a layer
// 5.8 %; after two rounds 1.09 mm3, 0.20 mm, 0.22 %; over-ablation max 25 -> 32 um, against the
// unguarded job's 110 um; the job 35.3 -> 37.2 min).
TEST(LaserMolar, ScanAndFinishTakesOffWhatTheGuardLeft) {
    const PreparedTooth& c = sample_case();
    const auto& guarded = guarded_sample_job();
    ASSERT_TRUE(guarded) << guarded.error().message;
    LaserPlanOptions po;
    po.junction_guard_cells = 2;
    LaserPath job = guarded->first;
    const std::size_t main_layers = job.layers.size();
    FinishingOptions fin;
    fin.rounds = 2;
    auto added = append_finishing_jobs(job, c.original, c.prepared, c.axis, po, fin);
    ASSERT_TRUE(added) << added.error().message;
    EXPECT_EQ(*added, 2);
    ASSERT_GT(job.layers.size(), main_layers);
    ASSERT_TRUE(validate_path(job)) << "one path along one beam";
    for (std::size_t l = 0; l < job.layers.size(); ++l) ASSERT_EQ(job.layers[l].index, int(l));
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto sim = AblationSimulator::create(c.original, std::make_shared<const LaserPath>(job), o);
    ASSERT_TRUE(sim) << sim.error().message;
    ASSERT_TRUE(sim->run());
    const auto m = sim->compare(c.prepared);
    ASSERT_TRUE(m);
    const AblationMetrics& g = guarded->second;
    std::printf(
        "  scan and finish, 2 rounds: job %.1f -> %.1f min; residual %.3f -> %.3f mm3, max %.1f "
        "-> %.1f um; floors beyond a layer %.2f -> %.2f %%; over-ablation max %.1f -> %.1f um, "
        "%.4f -> %.4f mm3\n",
        guarded->first.totals.time_s / 60, job.totals.time_s / 60, g.residual.volume_mm3,
        m->residual.volume_mm3, g.residual.max_mm * 1000, m->residual.max_mm * 1000,
        100 * g.floors.residual_beyond, 100 * m->floors.residual_beyond,
        g.over_ablation.max_mm * 1000, m->over_ablation.max_mm * 1000, g.over_ablation.volume_mm3,
        m->over_ablation.volume_mm3);
    EXPECT_LT(m->residual.volume_mm3, 0.5 * g.residual.volume_mm3);
    EXPECT_LT(m->floors.residual_beyond, 0.3 * g.floors.residual_beyond);
    EXPECT_LT(m->residual.max_mm, g.residual.max_mm);
    // Below the unguarded job's 0.10-0.11 mm.
    EXPECT_LT(m->over_ablation.max_mm, 0.07);
    EXPECT_LT(m->floors.over_beyond, 0.003);
    EXPECT_LT(job.totals.time_s, 1.15 * guarded->first.totals.time_s);
}

/// A real lower first molar crown (../shared/data, FDI 36) with the fixture's preparation; empty
/// when the data folder is absent.
std::optional<PreparedTooth> real_crown_fdi36() {
    const auto file = fixtures::shared_data("sjtu_teethrecon/per_tooth/Ref_Mesh_Tag=0_FDI=36.obj");
    if (!std::filesystem::exists(file)) return std::nullopt;
    auto crown = read_mesh(file);
    EXPECT_TRUE(crown) << crown.error().message;
    if (!crown) return std::nullopt;
    // +y is occlusal; the axis through the crown's centre.
    const BoundingBox box = bounding_box(*crown);
    const Axis axis{box.center(), Eigen::Vector3d::UnitY()};
    const auto [lo, hi] = laser_fixture::axial_extent(*crown, axis);
    PrepShape s;
    s.shoulder_height_mm = lo + 0.35 * (hi - lo);
    s.stump_mm = std::min(1.5, 0.3 * (hi - lo));
    std::printf(
        "FDI 36 crown: %zu faces, height %.2f mm, shoulder at %.2f mm above its lowest point\n",
        std::size_t(crown->n_faces()), hi - lo, s.shoulder_height_mm - lo);
    return laser_fixture::make_prepared(*crown, axis, s);
}

TEST(LaserMolar, RealCrownFdi36) {
    const auto c = real_crown_fdi36();
    if (!c) GTEST_SKIP() << "no FDI 36 crown (../shared/data is absent)";
    const JobFigures r = run_job(*c, "FDI 36 crown", 0.02);
    expect_within_tolerances(r);
}

// Scan and finish on the real crown (its enamel the fixed 1.5 mm shell): the guarded job and three
// finishing jobs (laser_finish_rounds 3, the stage's setting) against the single job.
TEST(LaserMolar, RealCrownFdi36ScanAndFinish) {
    const auto c = real_crown_fdi36();
    if (!c) GTEST_SKIP() << "no FDI 36 crown (../shared/data is absent)";
    auto single = plan_and_simulate(*c, {});
    ASSERT_TRUE(single) << single.error().message;
    LaserPlanOptions po;
    po.junction_guard_cells = 2;
    auto guarded = plan_and_simulate(*c, po);
    ASSERT_TRUE(guarded) << guarded.error().message;
    LaserPath job = guarded->first;
    FinishingOptions fin;
    fin.rounds = 3;
    auto added = append_finishing_jobs(job, c->original, c->prepared, c->axis, po, fin);
    ASSERT_TRUE(added) << added.error().message;
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto sim = AblationSimulator::create(c->original, std::make_shared<const LaserPath>(job), o);
    ASSERT_TRUE(sim) << sim.error().message;
    ASSERT_TRUE(sim->run());
    const auto m = sim->compare(c->prepared);
    ASSERT_TRUE(m);
    const AblationMetrics& a = single->second;
    std::printf(
        "  FDI 36, single job -> guarded + %d finishing jobs: %.1f -> %.1f min; residual max %.1f "
        "-> %.1f um, %.3f -> %.3f mm3; over-ablation max %.1f -> %.1f um, %.4f -> %.4f mm3; "
        "floors: residual beyond %.2f -> %.2f %%, cut beyond a pass %.2f -> %.2f %%\n",
        *added, single->first.totals.time_s / 60, job.totals.time_s / 60, a.residual.max_mm * 1000,
        m->residual.max_mm * 1000, a.residual.volume_mm3, m->residual.volume_mm3,
        a.over_ablation.max_mm * 1000, m->over_ablation.max_mm * 1000, a.over_ablation.volume_mm3,
        m->over_ablation.volume_mm3, 100 * a.floors.residual_beyond,
        100 * m->floors.residual_beyond, 100 * a.floors.over_beyond, 100 * m->floors.over_beyond);
    // Measured: residual max 245 -> 110 um, 1.60 -> 0.88 mm3; over-ablation max 56 -> 19 um,
    // 0.0052 -> 0.0040 mm3; floors 0.22 -> 0.09 % and 0.08 -> 0.03 %; 33.1 -> 34.7 min.
    EXPECT_LT(m->residual.max_mm, 0.6 * a.residual.max_mm);
    EXPECT_LT(m->residual.volume_mm3, 0.7 * a.residual.volume_mm3);
    EXPECT_LT(m->over_ablation.max_mm, 0.6 * a.over_ablation.max_mm);
    EXPECT_LE(m->over_ablation.volume_mm3, 1.1 * a.over_ablation.volume_mm3);
    EXPECT_LE(m->floors.over_beyond, a.floors.over_beyond + 0.001);
    EXPECT_LT(job.totals.time_s, 1.15 * single->first.totals.time_s);
}

}  // namespace
}  // namespace crownprep
