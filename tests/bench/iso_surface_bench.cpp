// Iso-surface benchmark on the peers' CBCT phantom (shared/peers/scripts/gen_phantom.py: 30.72 mm
// field of view, 256^3 at 0.12 mm or 512^3 at 0.06 mm, iso 1200 HU), so the numbers compare with
// VTK's vtkFlyingEdges3D in shared/peers/reference_results.txt.
//
// Input: $CROWNPREP_PHANTOM_DIR/phantom_<n>.raw (+ .json), default /tmp/phantom; generate with
//   /usr/bin/python3 shared/peers/scripts/gen_phantom.py --n 256 --out /tmp/phantom
// When the file is missing, an analytic stand-in is synthesised here (a superellipsoid "tooth"
// of 2800/1700 HU with a pulp in 650 HU "bone", Gaussian noise 60 HU): same size, similar but not
// identical triangle counts, and the benchmark says so in its label.
//
// Run: build-recon/tests/iso_surface_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "geometry/volume/iso_surface.h"

namespace {

using crownprep::geo::Volume;

/// Pulls the numbers after `"key": [` out of the peers' tiny JSON header.
bool json_triple(const std::string& text, const std::string& key, double out[3]) {
    const auto at = text.find("\"" + key + "\"");
    if (at == std::string::npos) return false;
    const auto open = text.find('[', at);
    if (open == std::string::npos) return false;
    std::string body = text.substr(open + 1, text.find(']', open) - open - 1);
    for (char& c : body)
        if (c == ',') c = ' ';
    std::istringstream in(body);
    return bool(in >> out[0] >> out[1] >> out[2]);
}

Volume synthesize(int n) {
    Volume v;
    v.dims = {n, n, n};
    const double vs = 30.72 / n;
    v.spacing_mm = Eigen::Vector3d::Constant(vs);
    v.origin_mm = Eigen::Vector3d::Constant(-(n - 1) / 2.0 * vs);
    v.hu.resize(v.num_voxels());
    std::mt19937 rng(11);
    std::normal_distribution<float> noise(0.f, 60.f);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Eigen::Vector3d p = v.voxel_to_patient(Eigen::Vector3d(i, j, k));
                const double q = std::pow(std::abs(p.x() / 5.2), 4) + std::pow(std::abs(p.y() / 5.6), 4) +
                                 std::pow(std::abs(p.z() / 10.0), 4);
                const double d = (std::pow(q, 0.25) - 1.0) * 5.0;  // ~ signed distance, mm
                const double pulp = std::hypot(p.x(), p.y()) - 1.0 + 0.0 * p.z();
                double hu = std::abs(p.y()) < 8.5 && p.z() < -1.8 ? 650.0 : 50.0;
                if (d < 0) hu = p.z() > 4.0 && d > -1.5 ? 2800.0 : 1700.0;
                if (d < -0.5 && pulp < 0 && std::abs(p.z()) < 7.0) hu = 40.0;
                v.hu[v.index(i, j, k)] = std::int16_t(std::lround(hu + noise(rng)));
            }
    return v;
}

struct Phantom {
    Volume volume;
    bool from_file = false;
};

const Phantom& phantom(int n) {
    static std::map<int, std::unique_ptr<Phantom>> cache;
    auto& slot = cache[n];
    if (slot) return *slot;
    slot = std::make_unique<Phantom>();
    const char* env = std::getenv("CROWNPREP_PHANTOM_DIR");
    const std::string dir = env && *env ? env : "/tmp/phantom";
    const std::string base = dir + "/phantom_" + std::to_string(n);
    std::ifstream js(base + ".json");
    std::ifstream raw(base + ".raw", std::ios::binary);
    if (js && raw) {
        std::stringstream ss;
        ss << js.rdbuf();
        double d[3], s[3], o[3];
        if (json_triple(ss.str(), "dims", d) && json_triple(ss.str(), "spacing", s) && json_triple(ss.str(), "origin", o)) {
            Volume& v = slot->volume;
            v.dims = {int(d[0]), int(d[1]), int(d[2])};
            v.spacing_mm = {s[0], s[1], s[2]};
            v.origin_mm = {o[0], o[1], o[2]};
            v.hu.resize(v.num_voxels());
            raw.read(reinterpret_cast<char*>(v.hu.data()), std::streamsize(v.hu.size() * sizeof(std::int16_t)));
            if (raw.gcount() == std::streamsize(v.hu.size() * sizeof(std::int16_t))) {
                slot->from_file = true;
                return *slot;
            }
        }
    }
    std::fprintf(stderr, "iso_surface_bench: %s.raw not found or unreadable; synthesising an analytic phantom\n",
                 base.c_str());
    slot->volume = synthesize(n);
    return *slot;
}

void BM_IsoSurface(benchmark::State& state) {
    const int n = int(state.range(0));
    const Phantom& ph = phantom(n);
    crownprep::geo::IsoSurfaceOptions opt;
    opt.threads = int(state.range(1));
    opt.close_at_border = false;  // like vtkFlyingEdges3D
    std::size_t tris = 0, verts = 0;
    for (auto _ : state) {
        auto r = crownprep::geo::extract_iso_surface(ph.volume, 1200.0, opt);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            break;
        }
        tris = r->num_triangles();
        verts = r->num_vertices();
        benchmark::DoNotOptimize(r->triangles.data());
    }
    state.counters["tris"] = double(tris);
    state.counters["verts"] = double(verts);
    state.counters["Mvox_per_s"] =
        benchmark::Counter(double(ph.volume.num_voxels()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
    state.SetLabel(ph.from_file ? "peers phantom" : "synthetic phantom");
}

BENCHMARK(BM_IsoSurface)
    ->ArgsProduct({{256, 512}, {1, 2}})
    ->ArgNames({"n", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
