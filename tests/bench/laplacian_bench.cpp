// Laplacian deformation timing, set up like the peers' `deform` step (/work/shared/peers README,
// section 4): ROI = whole mesh, 2.5 % handle around the highest vertex (a cusp tip) moved by
// (0.2, 0.2, 0.5) mm, 2.5 % anchor around the lowest vertex (root apex). create = build L + factorise
// (the peers' preprocess), solve = one back-substitution. Meshes: $CROWNPREP_PEERS_DATA/tooth_<k>k.stl
// (default /tmp/peers_icp), else generated icospheres.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "fixtures/fixtures.h"
#include "geometry/deform/laplacian_deformer.h"
#include "geometry/io/mesh_io.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;

namespace {

struct DeformCase {
    std::string name;
    geo::TriMesh mesh;
    std::vector<int> handle, anchor;
    Eigen::MatrixX3d targets;
};

std::vector<int> nearest_fraction(const geo::TriMesh& m, const Eigen::Vector3d& c, double fraction) {
    std::vector<int> ids(m.n_vertices());
    std::iota(ids.begin(), ids.end(), 0);
    const auto k = static_cast<std::size_t>(fraction * static_cast<double>(ids.size()));
    auto d = [&](int i) { return (geo::to_eigen(m.point(geo::TriMesh::VertexHandle(i))) - c).squaredNorm(); };
    std::partial_sort(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(k), ids.end(),
                      [&](int a, int b) { return d(a) < d(b) || (d(a) == d(b) && a < b); });
    ids.resize(k);
    std::sort(ids.begin(), ids.end());
    return ids;
}

std::unique_ptr<DeformCase> make_case(geo::TriMesh mesh, std::string name) {
    auto c = std::make_unique<DeformCase>();
    c->name = std::move(name);
    c->mesh = std::move(mesh);
    Eigen::Vector3d top(0, 0, -1e30), bottom(0, 0, 1e30);
    for (auto v : c->mesh.vertices()) {
        const Eigen::Vector3d p = geo::to_eigen(c->mesh.point(v));
        if (p.z() > top.z()) top = p;
        if (p.z() < bottom.z()) bottom = p;
    }
    c->handle = nearest_fraction(c->mesh, top, 0.025);
    c->anchor = nearest_fraction(c->mesh, bottom, 0.025);
    c->targets.resize(static_cast<Eigen::Index>(c->handle.size()), 3);
    for (std::size_t k = 0; k < c->handle.size(); ++k)
        c->targets.row(static_cast<Eigen::Index>(k)) =
            (geo::to_eigen(c->mesh.point(geo::TriMesh::VertexHandle(c->handle[k]))) + Eigen::Vector3d(0.2, 0.2, 0.5)).transpose();
    return c;
}

void bm_create(benchmark::State& state, const DeformCase* c) {
    for (auto _ : state) {
        auto d = geo::LaplacianDeformer::create(c->mesh, c->handle, {}, c->anchor);
        if (!d) { state.SkipWithError(d.error().message.c_str()); return; }
        benchmark::DoNotOptimize(d->factorizations());
    }
    state.counters["vertices"] = static_cast<double>(c->mesh.n_vertices());
}

void bm_solve(benchmark::State& state, const DeformCase* c) {
    auto d = geo::LaplacianDeformer::create(c->mesh, c->handle, {}, c->anchor);
    if (!d) { state.SkipWithError(d.error().message.c_str()); return; }
    for (auto _ : state) {
        auto X = d->solve(c->targets);
        benchmark::DoNotOptimize(X->data());
    }
    state.counters["vertices"] = static_cast<double>(c->mesh.n_vertices());
}

}  // namespace

int main(int argc, char** argv) {
    static std::vector<std::unique_ptr<DeformCase>> cases;
    const char* env = std::getenv("CROWNPREP_PEERS_DATA");
    const fs::path dir = env && *env ? fs::path(env) : fs::path("/tmp/peers_icp");
    for (const char* k : {"50k", "200k"}) {
        const fs::path p = dir / ("tooth_" + std::string(k) + ".stl");
        if (!fs::exists(p)) continue;
        auto m = geo::read_mesh(p);
        if (m) cases.push_back(make_case(std::move(*m), std::string("peer_tooth_") + k));
    }
    if (cases.empty())
        for (int level : {6, 7}) cases.push_back(make_case(crownprep::fixtures::icosphere(level, 5.0), "ico" + std::to_string(level)));
    for (const auto& c : cases) {
        benchmark::RegisterBenchmark(("laplacian_create/" + c->name).c_str(), bm_create, c.get())
            ->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true)->UseRealTime();
        benchmark::RegisterBenchmark(("laplacian_solve/" + c->name).c_str(), bm_solve, c.get())
            ->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true)->UseRealTime();
    }
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
