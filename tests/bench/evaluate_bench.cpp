// Preparation evaluation (stage 10) on a ~100k-triangle analytic preparation: the full evaluation
// (distances, margin, axis iteration, 72 sections, occlusal rays, maps) on 1 and 2 threads, without
// the maps, with a given axis, and the one-off precompute of the original. Target (DESIGN.md):
// redesign + evaluation of a 100k-triangle tooth within a frame or two on 2 cores.

#include <benchmark/benchmark.h>

#include "geometry/evaluate/analytic_prep_fixture.h"
#include "geometry/evaluate/preparation_evaluator.h"
#include "geometry/evaluate/surface_distance.h"

namespace {

using namespace crownprep;

// A ~130k-triangle preparation whose untouched root is re-meshed (like a scan: every root vertex
// needs an exact distance query), or shares the original's root vertices (like a designer that
// cuts the tooth along the margin: one hash lookup each).
const fixtures::AnalyticPrep& fixture(bool shared_root = false) {
    auto make = [](bool shared) {
        fixtures::AnalyticPrepParams p;
        p.columns = 400;
        p.row_spacing_mm = 0.08;
        p.frame = fixtures::y_up_tilted_frame();
        p.share_root_rows = shared;
        return fixtures::make_analytic_prep(p);
    };
    static const fixtures::AnalyticPrep remeshed = make(false);
    static const fixtures::AnalyticPrep shared = make(true);
    return shared_root ? shared : remeshed;
}

void run(benchmark::State& state, geo::EvaluateOptions o, bool shared_root = false) {
    const auto& f = fixture(shared_root);
    auto ev = geo::PreparationEvaluator::create(f.original);
    if (!ev) {
        state.SkipWithError(ev.error().message.c_str());
        return;
    }
    int passes = 0;
    for (auto _ : state) {
        auto e = ev->evaluate(f.prepared, o);
        if (!e) {
            state.SkipWithError(e.error().message.c_str());
            return;
        }
        passes = e->axis_iterations;
        benchmark::DoNotOptimize(e->shoulder_width.summary.mean);
    }
    state.counters["triangles"] = static_cast<double>(f.prepared.n_faces());
    state.counters["axis_passes"] = passes;
}

void BM_Evaluate(benchmark::State& state) {
    geo::EvaluateOptions o;
    o.threads = static_cast<int>(state.range(0));
    run(state, o);
}
BENCHMARK(BM_Evaluate)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EvaluateSharedRoot(benchmark::State& state) {
    geo::EvaluateOptions o;
    o.threads = static_cast<int>(state.range(0));
    run(state, o, true);
}
BENCHMARK(BM_EvaluateSharedRoot)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EvaluateSharedRootNoMaps(benchmark::State& state) {
    geo::EvaluateOptions o;
    o.threads = static_cast<int>(state.range(0));
    o.compute_maps = false;
    run(state, o, true);
}
BENCHMARK(BM_EvaluateSharedRootNoMaps)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_EvaluateNoMaps(benchmark::State& state) {
    geo::EvaluateOptions o;
    o.threads = static_cast<int>(state.range(0));
    o.compute_maps = false;
    run(state, o);
}
BENCHMARK(BM_EvaluateNoMaps)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EvaluateGivenAxis(benchmark::State& state) {
    geo::EvaluateOptions o;
    o.threads = static_cast<int>(state.range(0));
    o.axis = fixture().axis;
    run(state, o);
}
BENCHMARK(BM_EvaluateGivenAxis)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SignedDistances(benchmark::State& state) {
    // The per-vertex classification / thickness map alone (a third of an evaluation or more).
    const auto& f = fixture();
    const geo::SurfaceDistance d(geo::to_arrays(f.original));
    const auto points = geo::to_arrays(f.prepared).positions;
    for (auto _ : state) {
        auto v = d.signed_distances(points, static_cast<int>(state.range(0)));
        benchmark::DoNotOptimize(v.data());
    }
    state.counters["points"] = static_cast<double>(points.size());
}
BENCHMARK(BM_SignedDistances)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EvaluatorCreate(benchmark::State& state) {
    const auto& f = fixture();
    for (auto _ : state) {
        auto ev = geo::PreparationEvaluator::create(f.original);
        benchmark::DoNotOptimize(ev.has_value());
    }
    state.counters["triangles"] = static_cast<double>(f.original.n_faces());
}
BENCHMARK(BM_EvaluatorCreate)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
