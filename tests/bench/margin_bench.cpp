// Margin tracing: the drag update (one pick moves: two sub-paths searched, the loop re-smoothed,
// resampled and checked) on a ~200k-triangle synthetic crown-in-gingiva scan; target: one 60 Hz
// frame (16 ms).

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "geometry/margin/crown_fixture.h"
#include "geometry/margin/margin_tracer.h"

namespace {

using namespace crownprep;

const testing::CrownFixture& fixture() {
    static const testing::CrownFixture f = testing::crown_fixture(0.068);  // ~192k triangles
    return f;
}

std::vector<Eigen::Vector3d> picks_for(const testing::CrownFixture& f) {
    std::vector<Eigen::Vector3d> picks;
    for (int k = 0; k < 8; ++k) picks.push_back(f.margin_point(2 * std::numbers::pi * k / 8 + 0.2) + Eigen::Vector3d(0, 0, 0.15));
    return picks;
}

void BM_MarginTracerCreate(benchmark::State& state) {
    const auto& f = fixture();
    for (auto _ : state) {
        auto t = geo::MarginTracer::create(f.mesh);
        benchmark::DoNotOptimize(t.has_value());
    }
    state.counters["triangles"] = static_cast<double>(f.mesh.n_faces());
}

void BM_MarginDragUpdate(benchmark::State& state) {
    const auto& f = fixture();
    auto tracer = geo::MarginTracer::create(f.mesh);
    auto picks = picks_for(f);
    (void)tracer->trace_closed(picks);  // warm: all sub-paths cached
    const Eigen::Vector3d base = picks[3];
    int k = 0;
    for (auto _ : state) {
        // A new position every frame (along the margin and up the wall), never a cached one.
        const double t = 2 * std::numbers::pi * 3 / 8 + 0.2 + 0.004 * (k % 101);
        picks[3] = f.margin_point(t) + Eigen::Vector3d(0, 0, 0.05 + 0.003 * (k % 53));
        ++k;
        auto line = tracer->trace_closed(picks);
        if (!line) state.SkipWithError(line.error().message.c_str());
        benchmark::DoNotOptimize(line->points.data());
    }
    picks[3] = base;
    state.counters["triangles"] = static_cast<double>(f.mesh.n_faces());
    state.counters["expanded_last"] = static_cast<double>(tracer->last_expanded());
}

void BM_MarginSubPath(benchmark::State& state) {
    const auto& f = fixture();
    auto tracer = geo::MarginTracer::create(f.mesh);
    const auto picks = picks_for(f);
    for (auto _ : state) {
        auto p = tracer->path(picks[2], picks[3]);
        benchmark::DoNotOptimize(p->data());
    }
    state.counters["expanded"] = static_cast<double>(tracer->last_expanded());
}

void BM_MarginTraceAll(benchmark::State& state) {
    const auto& f = fixture();
    const auto picks = picks_for(f);
    for (auto _ : state) {
        auto tracer = geo::MarginTracer::create(f.mesh);  // fresh cache: all 8 sub-paths searched
        state.PauseTiming();
        state.ResumeTiming();
        auto line = tracer->trace_closed(picks);
        benchmark::DoNotOptimize(line->points.data());
    }
}

}  // namespace

BENCHMARK(BM_MarginTracerCreate)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_MarginDragUpdate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MarginSubPath)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MarginTraceAll)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
