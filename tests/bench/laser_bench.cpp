// Laser job on the sample molar (seed 1, the preparation of laser_molar_test.cpp: occlusal
// reduction 2 mm, shoulder 1 mm, 6° convergence, shoulder 0.4 mm above the CEJ): planning (the
// column model plus the layers; and the layers alone, what a parameter slider re-runs) and the
// full ablation simulation at 20 um and 10 um dexels, default laser. Targets (issue 12): plan
// <= 1 s, full simulation <= 10 s on 2 cores. Counters: the simulator's own bytes and the
// process's peak resident set (VmHWM, so it includes everything run before in the process).
//
// Scan and finish: the guarded plan and 3 finishing rounds (laser_finish_rounds 3).
// Also: reading the job's PATH.json back, beside nlohmann's DOM parse of the same text.
// Run: build/tests/laser_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <vector>
#include <string>

#include <nlohmann/json.hpp>

#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/path_json.h"
#include "geometry/laser/plan_laser_path.h"
#include "geometry/laser/prep_fixture.h"
#include "geometry/sample/molar.h"

namespace {

using namespace crownprep;
using namespace crownprep::geo;

/// Peak resident set of this process, MB (0 where /proc is absent).
double peak_rss_mb() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
    return 0.0;
}

const laser_fixture::PreparedTooth& molar() {
    static const laser_fixture::PreparedTooth c = [] {
        auto anatomy = make_molar(molar_params_from_seed(1));
        if (!anatomy) {
            std::fprintf(stderr, "make_molar: %s\n", anatomy.error().message.c_str());
            std::abort();
        }
        const Axis axis{anatomy->axis_origin, anatomy->axis_direction};
        double cej_top = -1e9;
        for (const auto& p : anatomy->cej)
            cej_top = std::max(cej_top, (p - axis.origin).dot(axis.direction.normalized()));
        laser_fixture::PrepShape s;
        s.shoulder_height_mm = cej_top + 0.4;
        return laser_fixture::make_prepared(anatomy->tooth, axis, s);
    }();
    return c;
}

const std::shared_ptr<const LaserPath>& molar_path() {
    static const std::shared_ptr<const LaserPath> p = [] {
        const auto& c = molar();
        auto path = plan_laser_path(c.original, c.prepared, c.axis);
        if (!path) {
            std::fprintf(stderr, "plan: %s\n", path.error().message.c_str());
            std::abort();
        }
        return std::make_shared<const LaserPath>(std::move(*path));
    }();
    return p;
}

void BM_LaserPlanSampleMolar(benchmark::State& state) {
    const auto& c = molar();
    double minutes = 0;
    for (auto _ : state) {
        auto path = plan_laser_path(c.original, c.prepared, c.axis);
        if (!path) {
            state.SkipWithError(path.error().message.c_str());
            return;
        }
        minutes = path->totals.time_s / 60.0;
        benchmark::DoNotOptimize(path->layers.size());
    }
    state.counters["job_min"] = minutes;
    state.counters["rss_peak_MB"] = peak_rss_mb();
}

/// The slider part alone, on 1 and on 2 workers (how much of it runs in parallel).
void BM_LaserPlanLayersOnly(benchmark::State& state) {
    const auto& c = molar();
    LaserPlanOptions options;
    options.threads = int(state.range(0));
    auto planner = LaserPlanner::create(c.original, c.prepared, c.axis, options);
    if (!planner) {
        state.SkipWithError(planner.error().message.c_str());
        return;
    }
    for (auto _ : state) {
        auto path = planner->plan(LaserParameters{});
        benchmark::DoNotOptimize(path.has_value());
    }
}

/// Scan and finish, what laser_finish_rounds = N adds to the plan: the guarded main job, then N
/// rounds of simulating the job so far and planning a finishing job from it (2 workers).
void BM_LaserPlanWithFinishing(benchmark::State& state) {
    const auto& c = molar();
    LaserPlanOptions options;
    options.threads = 2;
    options.junction_guard_cells = 2;
    FinishingOptions fin;
    fin.rounds = int(state.range(0));
    fin.threads = 2;
    double minutes = 0;
    int layers = 0;
    for (auto _ : state) {
        auto path = plan_laser_path(c.original, c.prepared, c.axis, LaserParameters{}, options);
        if (!path) {
            state.SkipWithError(path.error().message.c_str());
            return;
        }
        auto added =
            append_finishing_jobs(*path, c.original, c.prepared, c.axis, options, fin);
        if (!added) {
            state.SkipWithError(added.error().message.c_str());
            return;
        }
        minutes = path->totals.time_s / 60.0;
        layers = int(path->layers.size());
    }
    state.counters["job_min"] = minutes;
    state.counters["layers"] = layers;
    state.counters["rss_peak_MB"] = peak_rss_mb();
}

void BM_LaserSimulateSampleMolar(benchmark::State& state) {
    const auto& c = molar();
    const auto& path = molar_path();
    AblationOptions o;
    o.voxel_mm = double(state.range(0)) * 1e-3;
    std::size_t bytes = 0;
    double removed = 0;
    for (auto _ : state) {
        auto sim = AblationSimulator::create(c.original, path, o);
        if (!sim) {
            state.SkipWithError(sim.error().message.c_str());
            return;
        }
        if (!sim->run()) {
            state.SkipWithError("run failed");
            return;
        }
        bytes = sim->memory_bytes();
        removed = sim->removed_mm3();
    }
    state.counters["sim_MB"] = double(bytes) / 1e6;
    state.counters["removed_mm3"] = removed;
    state.counters["rss_peak_MB"] = peak_rss_mb();
}

/// The simulation's work for one display frame of the Laser panel's animation: advance by
/// 1/range(0) of the job (3600: the job in a minute at 60 Hz, the fastest speed issue 12 asks
/// for; 600: the job in 10 s) and re-extract every brick that changed. The window runs this on
/// a worker (laser_tool.cpp) and never waits for it; a step under 16.7 ms means the tooth's
/// surface keeps up with the head at display rate. Counters: bricks changed per frame and the
/// steps' median, 95th percentile and maximum (ms): the mean hides the slow frames.
void BM_LaserSimulateAnimationFrame(benchmark::State& state) {
    const auto& c = molar();
    const auto& path = molar_path();
    AblationOptions o;
    o.voxel_mm = 0.02;
    auto sim = AblationSimulator::create(c.original, path, o);
    if (!sim) {
        state.SkipWithError(sim.error().message.c_str());
        return;
    }
    (void)sim->take_dirty_bricks();  // the first frame shows the whole tooth, before timing
    const double dt = sim->job_time_s() / double(state.range(0));
    double changed = 0, frames = 0;
    std::vector<double> frame_ms;
    for (auto _ : state) {
        if (sim->finished()) {
            state.PauseTiming();
            sim = AblationSimulator::create(c.original, path, o);
            (void)sim->take_dirty_bricks();
            state.ResumeTiming();
        }
        const auto t0 = std::chrono::steady_clock::now();
        if (!sim->advance_to(sim->time_s() + dt)) {
            state.SkipWithError("advance failed");
            return;
        }
        const auto dirty = sim->take_dirty_bricks();
        std::size_t tris = 0;
        for (const BrickKey& b : dirty) tris += sim->brick_surface(b).triangles.size();
        benchmark::DoNotOptimize(tris);
        frame_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        changed += double(dirty.size());
        frames += 1;
    }
    state.counters["changed_bricks"] = frames > 0 ? changed / frames : 0.0;
    if (!frame_ms.empty()) {
        std::sort(frame_ms.begin(), frame_ms.end());
        const auto at = [&](double q) {
            return frame_ms[std::size_t(q * double(frame_ms.size() - 1))];
        };
        state.counters["p50_ms"] = at(0.5);
        state.counters["p95_ms"] = at(0.95);
        state.counters["max_ms"] = frame_ms.back();
    }
}

/// Reading the molar's PATH.json back (what reopening a saved case does): path_from_json, a pull
/// reader building the LaserPath, beside the peer, nlohmann's DOM parse of the same text alone
/// (the reader this replaced; building the path from the DOM cost more on top).
void BM_LaserPathJsonRead(benchmark::State& state) {
    static const std::string text = path_to_json(*molar_path());
    for (auto _ : state) {
        auto path = path_from_json(text);
        if (!path) {
            state.SkipWithError(path.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(path->layers.size());
    }
    state.counters["MB"] = double(text.size()) / 1e6;
}

void BM_LaserPathJsonReadNlohmannDom(benchmark::State& state) {
    static const std::string text = path_to_json(*molar_path());
    for (auto _ : state) {
        auto doc = nlohmann::json::parse(text);
        benchmark::DoNotOptimize(doc.size());
    }
    state.counters["MB"] = double(text.size()) / 1e6;
}

BENCHMARK(BM_LaserPlanSampleMolar)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LaserPlanLayersOnly)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LaserPlanWithFinishing)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LaserPathJsonRead)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LaserPathJsonReadNlohmannDom)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_LaserSimulateSampleMolar)
    ->Arg(20)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
// The whole job, frame by frame, at each speed.
BENCHMARK(BM_LaserSimulateAnimationFrame)
    ->Arg(3600)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3600);
BENCHMARK(BM_LaserSimulateAnimationFrame)->Arg(600)->Unit(benchmark::kMillisecond)->Iterations(600);

}  // namespace

BENCHMARK_MAIN();
