// Scan and finish: a planner on the simulator's own columns (LaserPlanner::create_finishing) sees
// exactly what a job left, and finishing jobs (append_finishing_jobs) take off what a half-done
// job left within the tolerances of a whole one.

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/plan_laser_path.h"
#include "laser_fixture.h"

namespace crownprep {
namespace {

using namespace geo;
using namespace laser_fixture;

const Axis kAxis{{0, 0, 0}, {0, 0, 1}};

/// The small block's whole job, and the same job stopped after its first `keep` layers.
struct HalfJob {
    LaserPath whole, half;
};

HalfJob half_job() {
    auto path = plan_laser_path(small_original(), small_prepared(), kAxis, LaserParameters{});
    EXPECT_TRUE(path) << path.error().message;
    HalfJob out{*path, *path};
    out.half.layers.resize(path->layers.size() / 2);
    out.half.totals = summarize_path(out.half);
    return out;
}

Result<AblationSimulator> simulated(const LaserPath& path) {
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto sim =
        AblationSimulator::create(small_original(), std::make_shared<const LaserPath>(path), o);
    if (!sim) return sim.error();
    if (auto ok = sim->run(); !ok) return ok.error();
    return sim;
}

TEST(LaserFinishing, APlannerOnTheSimulatorsColumnsSeesWhatIsLeft) {
    const HalfJob job = half_job();
    ASSERT_GE(job.whole.layers.size(), 4u);
    auto sim = simulated(job.half);
    ASSERT_TRUE(sim) << sim.error().message;
    const auto m = sim->compare(small_prepared());
    ASSERT_TRUE(m);
    ASSERT_GT(m->residual.volume_mm3, 1.0) << "half the job leaves much of the 4.2 mm3";
    for (int guard : {0, 1, 2}) {
        LaserPlanOptions o;
        o.junction_guard_cells = guard;
        auto planner = LaserPlanner::create_finishing(*sim, small_prepared(), kAxis, o);
        ASSERT_TRUE(planner) << planner.error().message;
        // The same columns and the same design: what it plans to remove is the residual (the
        // guard only recounts tissues; it must not put back what the job removed).
        EXPECT_NEAR(planner->removal_volume_mm3(), m->residual.volume_mm3,
                    0.005 * m->residual.volume_mm3)
            << "guard " << guard;
        EXPECT_NEAR(planner->grid_mm(), sim->voxel_mm(), 1e-12);
        EXPECT_LT((planner->beam_direction() - job.half.direction).norm(), 1e-9);
    }
}

TEST(LaserFinishing, FinishingJobsCompleteAHalfDoneJobWithinTheWholeJobsTolerances) {
    const HalfJob job = half_job();
    LaserPath finished = job.half;
    FinishingOptions fin;
    fin.rounds = 2;
    auto added =
        append_finishing_jobs(finished, small_original(), small_prepared(), kAxis, {}, fin);
    ASSERT_TRUE(added) << added.error().message;
    EXPECT_GE(*added, 1);
    ASSERT_TRUE(validate_path(finished));
    ASSERT_EQ(finished.finishing_starts.size(), std::size_t(*added));
    EXPECT_EQ(finished.finishing_starts.front(), int(job.half.layers.size()))
        << "the first finishing layer follows the main job's last";
    auto whole = simulated(job.whole);
    auto done = simulated(finished);
    ASSERT_TRUE(whole && done);
    const auto mw = whole->compare(small_prepared());
    const auto md = done->compare(small_prepared());
    ASSERT_TRUE(mw && md);
    const double pass_d = track_profile(finished.laser, finished.material.dentine).pass_depth_mm;
    std::printf(
        "half job + %d finishing jobs: %zu layers (whole job %zu); residual max %.1f um (whole "
        "%.1f), %.4f mm3 (whole %.4f); over-ablation max %.1f um (whole %.1f)\n",
        *added, finished.layers.size(), job.whole.layers.size(), md->residual.max_mm * 1000,
        mw->residual.max_mm * 1000, md->residual.volume_mm3, mw->residual.volume_mm3,
        md->over_ablation.max_mm * 1000, mw->over_ablation.max_mm * 1000);
    // (Measured: residual max 32 um, 0.077 mm3; the whole job 42 um, 0.090 mm3, most of it the
    // block's outer edge, which the lines' flanks reach last.)
    EXPECT_LE(md->residual.max_mm, finished.laser.layer_step_mm);
    EXPECT_LE(md->residual.volume_mm3, 1.1 * mw->residual.volume_mm3);
    EXPECT_LE(md->over_ablation.max_mm, std::max(1.6 * pass_d, mw->over_ablation.max_mm));
}

// A simulator extended by the rest of the job ends where one that ran the whole job from the
// start does (the scan of each round goes on from the last), and refuses what is not an extension.
TEST(LaserFinishing, AnExtendedSimulationEqualsTheWholeOne) {
    const HalfJob job = half_job();
    auto sim = simulated(job.half);
    ASSERT_TRUE(sim) << sim.error().message;
    const double half_time = sim->time_s();
    ASSERT_TRUE(sim->extend(std::make_shared<const LaserPath>(job.whole)));
    EXPECT_EQ(sim->time_s(), half_time) << "what was simulated stays";
    EXPECT_FALSE(sim->finished());
    ASSERT_TRUE(sim->run());
    auto whole = simulated(job.whole);
    ASSERT_TRUE(whole);
    EXPECT_EQ(sim->job_time_s(), whole->job_time_s());
    EXPECT_EQ(sim->removed_mm3(), whole->removed_mm3());
    const auto a = sim->compare(small_prepared()), b = whole->compare(small_prepared());
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->residual.volume_mm3, b->residual.volume_mm3);
    EXPECT_EQ(a->over_ablation.max_mm, b->over_ablation.max_mm);
    // Not an extension: fewer layers, another laser.
    auto fewer = std::make_shared<LaserPath>(job.half);
    fewer->layers.resize(1);
    fewer->totals = summarize_path(*fewer);
    const auto refused = sim->extend(fewer);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("fewer layers"), std::string::npos);
    auto other = std::make_shared<LaserPath>(job.whole);
    other->laser.scan_speed_mm_s *= 2;
    EXPECT_FALSE(sim->extend(other));
    EXPECT_EQ(sim->job_time_s(), whole->job_time_s()) << "a refusal changes nothing";
}

TEST(LaserFinishing, NoRoundsLeaveTheJobAsItIsAndTooManyAreRefused) {
    const HalfJob job = half_job();
    LaserPath same = job.half;
    auto none = append_finishing_jobs(same, small_original(), small_prepared(), kAxis, {}, {});
    ASSERT_TRUE(none) << none.error().message;
    EXPECT_EQ(*none, 0);
    EXPECT_EQ(same.layers.size(), job.half.layers.size());
    EXPECT_EQ(same.totals.time_s, job.half.totals.time_s);
    for (int rounds : {-1, 9}) {
        FinishingOptions fin;
        fin.rounds = rounds;
        LaserPath p = job.half;
        auto r = append_finishing_jobs(p, small_original(), small_prepared(), kAxis, {}, fin);
        ASSERT_FALSE(r) << rounds;
        EXPECT_EQ(r.error().code, ErrorCode::InvalidInput);
        EXPECT_NE(r.error().message.find("[0, 8]"), std::string::npos) << r.error().message;
        EXPECT_EQ(p.layers.size(), job.half.layers.size()) << "nothing appended";
    }
}

TEST(LaserFinishing, AWholeJobLeavesAFinishingJobLittleToDo) {
    const HalfJob job = half_job();
    auto sim = simulated(job.whole);
    ASSERT_TRUE(sim) << sim.error().message;
    auto planner = LaserPlanner::create_finishing(*sim, small_prepared(), kAxis, {});
    ASSERT_TRUE(planner) << planner.error().message;
    const auto m = sim->compare(small_prepared());
    ASSERT_TRUE(m);
    EXPECT_NEAR(planner->removal_volume_mm3(), m->residual.volume_mm3,
                0.005 * m->residual.volume_mm3);
    EXPECT_LT(planner->removal_volume_mm3(), 0.03 * m->design_removal_mm3);
    auto more = planner->plan(LaserParameters{});
    ASSERT_TRUE(more) << more.error().message;
    EXPECT_LT(more->totals.time_s, 0.1 * job.whole.totals.time_s);
}

}  // namespace
}  // namespace crownprep
