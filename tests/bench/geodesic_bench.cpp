// Heat-method geodesics: precompute (assembly + 2 factorisations) and one query, on cube-sphere
// meshes with the vertex/face counts of the peers' CGAL Heat_method_3 runs (12 n² faces,
// 6 n² + 2 vertices: 6146 / 25352 / 99848 / 249698 vertices); radius 6.53 mm (area 536 mm²,
// the peers' molar). The CGAL reference on this machine (Direct, total incl. one query):
// 15.4 / 116 / 1437 / 5134 ms; query 1.15 / 6.6 / 32 / 92 ms (/work/shared/peers/reference_results.txt).

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <cstdlib>
#include <memory>
#include <filesystem>
#include <tuple>

#include "geometry/geodesic/heat_geodesics.h"
#include "geometry/io/mesh_io.h"

namespace {

using namespace crownprep::geo;

MeshArrays cube_sphere(int n, double radius) {
    MeshArrays s;
    std::map<std::tuple<long, long, long>, std::uint32_t> index;
    auto vid = [&](const Eigen::Vector3d& c) {
        const auto key = std::make_tuple(std::lround(c.x() * 1e6), std::lround(c.y() * 1e6), std::lround(c.z() * 1e6));
        auto it = index.find(key);
        if (it != index.end()) return it->second;
        // Equal-angle cube mapping spreads the vertices more evenly than plain normalisation.
        Eigen::Vector3d t(std::tan(c.x() * M_PI / 4), std::tan(c.y() * M_PI / 4), std::tan(c.z() * M_PI / 4));
        s.positions.push_back(radius * t.normalized());
        const auto id = static_cast<std::uint32_t>(s.positions.size() - 1);
        index.emplace(key, id);
        return id;
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            auto corner = [&](int i, int j) {
                Eigen::Vector3d c;
                c[axis] = sign;
                c[u] = -1.0 + 2.0 * i / n;
                c[v] = -1.0 + 2.0 * j / n;
                return vid(c);
            };
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    const auto a = corner(i, j), b = corner(i + 1, j), c = corner(i + 1, j + 1), d = corner(i, j + 1);
                    if (sign > 0) {
                        s.triangles.push_back({a, b, c});
                        s.triangles.push_back({a, c, d});
                    } else {
                        s.triangles.push_back({a, c, b});
                        s.triangles.push_back({a, d, c});
                    }
                }
        }
    return s;
}

const MeshArrays& mesh_for(int n) {
    static std::map<int, MeshArrays> cache;
    auto it = cache.find(n);
    if (it == cache.end()) it = cache.emplace(n, cube_sphere(n, 6.53)).first;
    return it->second;
}

void BM_HeatPrecomputeAndQuery(benchmark::State& state) {
    const MeshArrays& m = mesh_for(static_cast<int>(state.range(0)));
    HeatOptions opt;
    opt.parallel_factorisation = state.range(1) != 0;
    for (auto _ : state) {
        auto heat = HeatGeodesics::create(m, opt);
        if (!heat) state.SkipWithError(heat.error().message.c_str());
        auto d = heat->distance_from({0});
        benchmark::DoNotOptimize(d->data());
    }
    state.counters["vertices"] = static_cast<double>(m.num_vertices());
    state.counters["faces"] = static_cast<double>(m.num_triangles());
}

void BM_HeatQuery(benchmark::State& state) {
    const MeshArrays& m = mesh_for(static_cast<int>(state.range(0)));
    auto heat = HeatGeodesics::create(m);
    int src = 0;
    for (auto _ : state) {
        auto d = heat->distance_from({src});
        src = (src + 7919) % static_cast<int>(m.num_vertices());
        benchmark::DoNotOptimize(d->data());
    }
    state.counters["vertices"] = static_cast<double>(m.num_vertices());
}

/// The peers' own tooth meshes ($CROWNPREP_PEERS_DATA/tooth_<k>k.stl, default /tmp/peers_icp), so
/// the comparison with geodesic_cgal runs on the same triangles; source = the highest vertex, as
/// the peers do.
const MeshArrays* peer_tooth(int k) {
    static std::map<int, std::unique_ptr<MeshArrays>> cache;
    auto it = cache.find(k);
    if (it != cache.end()) return it->second.get();
    const char* env = std::getenv("CROWNPREP_PEERS_DATA");
    const std::filesystem::path file = std::filesystem::path(env ? env : "/tmp/peers_icp") / ("tooth_" + std::to_string(k) + "k.stl");
    std::unique_ptr<MeshArrays> m;
    if (std::filesystem::exists(file))
        if (auto mesh = read_mesh(file)) m = std::make_unique<MeshArrays>(to_arrays(*mesh));
    return cache.emplace(k, std::move(m)).first->second.get();
}

int highest_vertex(const MeshArrays& m) {
    int best = 0;
    for (std::size_t i = 1; i < m.positions.size(); ++i)
        if (m.positions[i].z() > m.positions[static_cast<std::size_t>(best)].z()) best = static_cast<int>(i);
    return best;
}

void BM_HeatPeerTooth(benchmark::State& state) {
    const MeshArrays* m = peer_tooth(static_cast<int>(state.range(0)));
    if (!m) {
        state.SkipWithError("peer tooth mesh missing: python3 /work/shared/peers/scripts/gen_meshes.py --out /tmp/peers_icp");
        return;
    }
    const int source = highest_vertex(*m);
    for (auto _ : state) {
        auto heat = HeatGeodesics::create(*m);
        if (!heat) state.SkipWithError(heat.error().message.c_str());
        auto d = heat->distance_from({source});
        benchmark::DoNotOptimize(d->data());
    }
    state.counters["vertices"] = static_cast<double>(m->num_vertices());
    state.counters["faces"] = static_cast<double>(m->num_triangles());
}

void BM_HeatPeerToothQuery(benchmark::State& state) {
    const MeshArrays* m = peer_tooth(static_cast<int>(state.range(0)));
    if (!m) {
        state.SkipWithError("peer tooth mesh missing");
        return;
    }
    auto heat = HeatGeodesics::create(*m);
    int src = highest_vertex(*m);
    for (auto _ : state) {
        auto d = heat->distance_from({src});
        src = (src + 7919) % static_cast<int>(m->num_vertices());
        benchmark::DoNotOptimize(d->data());
    }
    state.counters["vertices"] = static_cast<double>(m->num_vertices());
}

}  // namespace

BENCHMARK(BM_HeatPeerTooth)->Arg(50)->Arg(200)->Arg(500)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeatPeerToothQuery)->Arg(50)->Arg(200)->Arg(500)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeatPrecomputeAndQuery)
    ->ArgsProduct({{32, 65, 129, 204}, {1}})
    ->Args({129, 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeatQuery)->Arg(32)->Arg(65)->Arg(129)->Arg(204)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
