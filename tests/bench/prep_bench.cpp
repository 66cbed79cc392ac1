// Preparation design on the built-in sample (seed 1, ~131k triangles): the precompute
// (PreparationDesigner::create: the cut, the occlusal height field, the BVH, the pulp grid) and
// the live redesign (design() with the parameters changed every iteration, as a slider does);
// target for the redesign: one 60 Hz frame (16 ms) on 2 cores.
//
// Measured 2026-12-17 on the 2-core build machine (load average ~6, shared; medians of 5
// repetitions, wall / CPU): create 844 / 535 ms (with pulp 2005 / 898 ms); redesign 7.8 / 3.2 ms
// (with pulp 9.0 / 4.4 ms; 96k output triangles); smoothing drag 13.8 / 5.4 ms; a new margin
// height 1466 / 563 ms (a re-cut; the last four heights stay cached).

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "geometry/prep/preparation_designer.h"
#include "geometry/sample/molar.h"

namespace {

using namespace crownprep;

const geo::MolarAnatomy& sample() {
    static const geo::MolarAnatomy a = *geo::make_molar(geo::molar_params_from_seed(1));
    return a;
}

geo::PreparationInput input(bool pulp) {
    const auto& a = sample();
    geo::PreparationInput in;
    in.tooth = &a.tooth;
    in.margin = a.gingival_margin;
    in.axis.origin = a.axis_origin;
    in.axis.direction = a.axis_direction;
    if (pulp) in.pulp = &a.pulp;
    in.mesial_direction = a.local_to_scan.linear() * Eigen::Vector3d::UnitX();
    in.lingual_direction = a.local_to_scan.linear() * Eigen::Vector3d::UnitY();
    return in;
}

void BM_DesignerCreate(benchmark::State& state) {
    const bool pulp = state.range(0) != 0;
    for (auto _ : state) {
        auto d = geo::PreparationDesigner::create(input(pulp));
        if (!d) state.SkipWithError(d.error().message.c_str());
        benchmark::DoNotOptimize(d.has_value());
    }
    state.counters["triangles"] = static_cast<double>(sample().tooth.n_faces());
}
BENCHMARK(BM_DesignerCreate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

/// Alternates the paper's two standards, with the convergence nudged every iteration so that
/// nothing is ever the same design twice (the margin height and the smoothing stay, as while
/// dragging the other sliders).
void BM_Redesign(benchmark::State& state) {
    const bool pulp = state.range(0) != 0;
    auto d = geo::PreparationDesigner::create(input(pulp));
    if (!d) {
        state.SkipWithError(d.error().message.c_str());
        return;
    }
    geo::PreparationParams params[2] = {
        geo::preparation_preset(geo::PreparationPreset::PaperStandardA),
        geo::preparation_preset(geo::PreparationPreset::PaperStandardB)};
    (void)d->design(params[0]);  // warm: the smoothing field is cached from here on
    std::size_t k = 0, triangles = 0;
    for (auto _ : state) {
        geo::PreparationParams p = params[k % 2];
        p.convergence_rad += 0.001 * static_cast<double>(k % 17) * std::numbers::pi / 180.0;
        ++k;
        auto r = d->design(p);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            break;
        }
        triangles = r->mesh.triangles.size();
        benchmark::DoNotOptimize(r->mesh.positions.data());
    }
    state.counters["out_triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_Redesign)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// A fissure-smoothing drag: the Gaussian of the height field is recomputed every time.
void BM_RedesignSmoothing(benchmark::State& state) {
    auto d = geo::PreparationDesigner::create(input(false));
    if (!d) {
        state.SkipWithError(d.error().message.c_str());
        return;
    }
    geo::PreparationParams p = geo::preparation_preset(geo::PreparationPreset::PaperStandardA);
    std::size_t k = 0;
    for (auto _ : state) {
        p.fissure_smoothing_mm = 0.05 + 0.01 * static_cast<double>(k++ % 20);
        auto r = d->design(p);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(r->mesh.positions.data());
    }
}
BENCHMARK(BM_RedesignSmoothing)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// A margin-height drag: each new height cuts the tooth again (then it is cached).
void BM_RedesignMarginHeight(benchmark::State& state) {
    auto d = geo::PreparationDesigner::create(input(false));
    if (!d) {
        state.SkipWithError(d.error().message.c_str());
        return;
    }
    geo::PreparationParams p = geo::preparation_preset(geo::PreparationPreset::PaperStandardB);
    std::size_t k = 0;
    for (auto _ : state) {
        p.margin_height_mm = 0.1 + 0.05 * static_cast<double>(k++ % 20);
        auto r = d->design(p);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(r->mesh.positions.data());
    }
}
BENCHMARK(BM_RedesignMarginHeight)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
