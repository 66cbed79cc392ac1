// Loading a 1M-triangle binary STL: read_mesh (parse, weld, repairs check, TriMesh) and the raw
// parse + weld to MeshArrays. The file is generated once under the temp folder: a closed torus
// of 1000 × 500 quads = 1,000,000 triangles, 500,000 vertices.
//
// Run: mesh_load_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "geometry/io/mesh_io.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;

namespace {

constexpr int kU = 1000, kV = 500;

geo::TriMesh torus(double major_mm, double minor_mm) {
    geo::MeshArrays s;
    s.positions.reserve(kU * kV);
    for (int i = 0; i < kU; ++i)
        for (int j = 0; j < kV; ++j) {
            const double a = 2 * M_PI * i / kU, b = 2 * M_PI * j / kV;
            const double r = major_mm + minor_mm * std::cos(b);
            s.positions.emplace_back(r * std::cos(a), r * std::sin(a), minor_mm * std::sin(b));
        }
    auto id = [](int i, int j) { return static_cast<std::uint32_t>((i % kU) * kV + (j % kV)); };
    for (int i = 0; i < kU; ++i)
        for (int j = 0; j < kV; ++j) {
            s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    auto m = geo::build_trimesh(s);
    return m ? std::move(m).value() : geo::TriMesh{};
}

const fs::path& stl_path() {
    static const fs::path path = [] {
        const fs::path p = fs::temp_directory_path() / "crownprep_bench_torus_1m.stl";
        std::error_code ec;
        if (fs::file_size(p, ec) != 84 + 50ull * 2 * kU * kV) {
            auto w = geo::write_mesh(p, torus(20.0, 6.0));
            if (!w) std::fprintf(stderr, "cannot write %s: %s\n", p.c_str(), w.error().message.c_str());
        }
        return p;
    }();
    return path;
}

void BM_ReadMeshStl1M(benchmark::State& state) {
    const fs::path& p = stl_path();
    for (auto _ : state) {
        auto m = geo::read_mesh(p);
        if (!m) state.SkipWithError(m.error().message.c_str());
        benchmark::DoNotOptimize(m);
    }
    state.SetItemsProcessed(state.iterations() * 2 * kU * kV);
}
BENCHMARK(BM_ReadMeshStl1M)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ParseStlToArrays1M(benchmark::State& state) {
    const fs::path& p = stl_path();
    for (auto _ : state) {
        auto a = geo::read_mesh_arrays(p);
        if (!a) state.SkipWithError(a.error().message.c_str());
        benchmark::DoNotOptimize(a);
    }
    state.SetItemsProcessed(state.iterations() * 2 * kU * kV);
}
BENCHMARK(BM_ParseStlToArrays1M)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WriteMeshStl1M(benchmark::State& state) {
    auto m = geo::read_mesh(stl_path());
    if (!m) {
        state.SkipWithError(m.error().message.c_str());
        return;
    }
    const fs::path out = fs::temp_directory_path() / "crownprep_bench_torus_1m_out.stl";
    for (auto _ : state) {
        auto w = geo::write_mesh(out, *m);
        if (!w) state.SkipWithError(w.error().message.c_str());
    }
    fs::remove(out);
}
BENCHMARK(BM_WriteMeshStl1M)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
