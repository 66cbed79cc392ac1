// Point-to-plane ICP on the peers' pairs (/work/shared/peers: tooth_<k>k_icp_src.ply, 30 % of the
// vertices moved 5 deg about (1,2,3) through the centroid and 1 mm, against all vertices of
// tooth_<k>k.stl with area-weighted normals), timed like the peers: KD-tree build + registration
// from identity, max pair distance 2.5 mm, <= 100 iterations. Peer data folder: $CROWNPREP_PEERS_DATA
// (default /tmp/peers_icp; generate with /usr/bin/python3 /work/shared/peers/scripts/gen_meshes.py
// --out /tmp/peers_icp --sizes 50k,200k,500k). Without it, the same kind of pair is generated
// from a bumpy icosphere. Counters: iters, rot_err_deg, trans_err_mm (vs the ground truth).

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "fixtures/fixtures.h"
#include "geometry/io/mesh_io.h"
#include "geometry/registration/align_icp.h"
#include "geometry/registration/vertex_normals.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

struct IcpCase {
    std::string name;
    std::vector<Vector3d> src;                 // moving points
    std::vector<Vector3d> tgt, tgt_normals;    // fixed points + normals
    Isometry3d truth = Isometry3d::Identity(); // moving -> fixed
};

bool read_ply_points(const fs::path& path, std::vector<Vector3d>& pts) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::string line;
    std::size_t n = 0;
    int props = 0;
    while (std::getline(in, line)) {
        if (line.rfind("element vertex", 0) == 0) n = std::stoul(line.substr(15));
        if (line.rfind("property float", 0) == 0) ++props;
        if (line == "end_header") break;
    }
    if (props != 6 || n == 0) return false;
    std::vector<float> buf(n * 6);
    in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * sizeof(float)));
    if (!in) return false;
    pts.resize(n);
    for (std::size_t i = 0; i < n; ++i) pts[i] = Vector3d(buf[6 * i], buf[6 * i + 1], buf[6 * i + 2]);
    return true;
}

bool load_peer_case(const fs::path& dir, const std::string& k, IcpCase& c) {
    const fs::path stl = dir / ("tooth_" + k + ".stl"), ply = dir / ("tooth_" + k + "_icp_src.ply"),
                   gt = dir / ("tooth_" + k + "_icp_gt.json");
    if (!fs::exists(stl) || !fs::exists(ply) || !fs::exists(gt)) return false;
    auto mesh = geo::read_mesh(stl);
    if (!mesh) { std::fprintf(stderr, "icp_bench: %s\n", mesh.error().message.c_str()); return false; }
    const geo::MeshArrays a = geo::handle_indexed_arrays(*mesh);
    c.tgt = a.positions;
    c.tgt_normals = geo::area_weighted_vertex_normals(a.positions, a.triangles);
    if (!read_ply_points(ply, c.src)) return false;
    std::ifstream in(gt);
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded()) return false;
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
        for (int col = 0; col < 4; ++col) M(r, col) = j["T_source_from_target"][static_cast<std::size_t>(r)][static_cast<std::size_t>(col)].get<double>();
    Isometry3d src_from_tgt = Isometry3d::Identity();
    src_from_tgt.linear() = M.topLeftCorner<3, 3>();
    src_from_tgt.translation() = M.topRightCorner<3, 1>();
    c.truth = src_from_tgt.inverse();
    c.name = "peer_tooth_" + k;
    return true;
}

IcpCase generated_case(int level) {
    IcpCase c;
    geo::TriMesh m = crownprep::fixtures::icosphere(level, 1.0);
    for (auto v : m.vertices()) {  // molar-ish: flattened, with cusp-like bumps
        Vector3d n = geo::to_eigen(m.point(v)).normalized();
        const double f = 0.15 * std::sin(3.0 * n.x() + 1.0) * std::cos(2.0 * n.y() - 0.5) + 0.1 * std::pow(std::max(0.0, n.z()), 3) * std::cos(6 * n.x()) * std::cos(6 * n.y());
        m.set_point(v, geo::to_point(Vector3d(5.5 * n.x(), 5.2 * n.y(), 9.0 * n.z()) * (1.0 + f)));
    }
    const geo::MeshArrays a = geo::handle_indexed_arrays(m);
    c.tgt = a.positions;
    c.tgt_normals = geo::area_weighted_vertex_normals(a.positions, a.triangles);
    Vector3d ctr = Vector3d::Zero();
    for (const auto& p : c.tgt) ctr += p;
    ctr /= static_cast<double>(c.tgt.size());
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = ctr - T.linear() * ctr + Vector3d(0.6, -0.5, 0.62).normalized();
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (const auto& p : c.tgt) {  // deterministic 30 % subset
        h ^= h << 13; h ^= h >> 7; h ^= h << 17;
        if ((h % 1000) < 300) c.src.push_back(T * p);
    }
    c.truth = T.inverse();
    c.name = "generated_ico" + std::to_string(level);
    return c;
}

void bm_icp(benchmark::State& state, const IcpCase* c) {
    geo::IcpOptions opt;
    opt.metric = geo::IcpMetric::PointToPlane;
    opt.max_pair_distance_mm = 2.5;
    opt.max_iterations = 100;
    opt.adaptive_sigma = 0.0;  // as the peers: distance rejection only
    opt.record_history = false;
    opt.threads = 2;
    geo::IcpResult last;
    for (auto _ : state) {
        auto target = geo::IcpTarget::create(c->tgt, c->tgt_normals);  // kd-tree build is timed, as for the peers
        auto r = target->align(c->src, {}, Isometry3d::Identity(), opt);
        if (!r) { state.SkipWithError(r.error().message.c_str()); return; }
        last = *r;
        benchmark::DoNotOptimize(last.moving_to_fixed);
    }
    const Eigen::Matrix3d R = last.moving_to_fixed.linear().transpose() * c->truth.linear();
    const Vector3d s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
    state.counters["src_pts"] = static_cast<double>(c->src.size());
    state.counters["tgt_pts"] = static_cast<double>(c->tgt.size());
    state.counters["iters"] = last.iterations;
    state.counters["rms_mm"] = last.rms_mm;
    state.counters["rot_err_deg"] = std::atan2(0.5 * s.norm(), 0.5 * (R.trace() - 1.0)) * 180.0 / M_PI;
    state.counters["trans_err_mm"] = (last.moving_to_fixed.translation() - c->truth.translation()).norm();
}

}  // namespace

int main(int argc, char** argv) {
    static std::vector<std::unique_ptr<IcpCase>> cases;
    const char* env = std::getenv("CROWNPREP_PEERS_DATA");
    const fs::path dir = env && *env ? fs::path(env) : fs::path("/tmp/peers_icp");
    for (const char* k : {"50k", "200k", "500k"}) {
        auto c = std::make_unique<IcpCase>();
        if (load_peer_case(dir, k, *c)) cases.push_back(std::move(c));
    }
    if (cases.empty()) {
        std::fprintf(stderr, "icp_bench: no peer data in %s; using generated pairs\n", dir.string().c_str());
        for (int level : {5, 6, 7}) cases.push_back(std::make_unique<IcpCase>(generated_case(level)));
    }
    for (const auto& c : cases)
        benchmark::RegisterBenchmark(("icp_p2plane/" + c->name).c_str(), bm_icp, c.get())
            ->Unit(benchmark::kMillisecond)
            ->Repetitions(5)
            ->ReportAggregatesOnly(true)
            ->UseRealTime();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
