// Reading a 512-slice CT series (512 x 512 int16 per slice, one file per slice, explicit VR little
// endian) with read_dicom_series: header scan, ordering and spacing checks, decoding, HU. The
// series is the peers' (shared/peers/scripts/gen_phantom.py --n 512 --dicom), so the figure
// compares with `dicom_read`'s gdcm::ImageReader loop in shared/peers/reference_results.txt
// (scripts/bench_dicom_vs_peer.sh runs both on the same files).
//
// Input, the first that is there:
//   1. $CROWNPREP_DICOM_DIR (default /tmp/peers_big/phantom_512_dicom), a folder of 512 .dcm files;
//   2. the peers' raw phantom $CROWNPREP_PHANTOM_RAW (default /tmp/peers_big/phantom_512.raw, from
//      gen_phantom.py --n 512 without --dicom, e.g. where pydicom is missing), written once as a
//      series by our writer (GDCM) into that folder, or into phantom_512_dicom_crownprep next to
//      the raw file when the folder is the default one;
//   3. a synthetic 512^3 series written once by our writer under the temp folder.
// The label says which; checksum_ok compares the voxel sum with the raw phantom when there is one.
// Warm page cache: one untimed read first.
//
// Run: dicom_read_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <gdcmImageReader.h>

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "geometry/volume/dicom_series.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;

namespace {

constexpr int kN = 512;

struct Series {
    fs::path dir;
    std::string label;
    long long raw_checksum = 0;  ///< sum of the raw phantom's voxels (0: no raw file)
};

std::size_t count_dcm(const fs::path& dir) {
    std::error_code ec;
    std::size_t n = 0;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        n += it->path().extension() == ".dcm";
    return n;
}

std::string env_or(const char* name, const char* fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

/// Writes `v` as a series into `dir` (replacing what is there).
bool write_series(const fs::path& dir, const geo::Volume& v) {
    geo::DicomWriteOptions opt;
    opt.uid_seed = 512;
    opt.overwrite = true;
    opt.series_description = "peers phantom 512, written by crownprep";
    auto w = geo::write_dicom_series(dir, v, opt);
    if (!w) std::fprintf(stderr, "dicom_read_bench: %s\n", w.error().message.c_str());
    return bool(w);
}

/// The peers' 512^3 raw phantom (x fastest; 0.06 mm voxels, origin from its JSON header, which
/// is only used for the slice positions: (-15.33, -15.33, -18.08) when unreadable).
std::optional<geo::Volume> read_raw_phantom(const fs::path& raw, long long& checksum) {
    std::error_code ec;
    if (fs::file_size(raw, ec) != 2ull * kN * kN * kN) return std::nullopt;
    geo::VoxelGrid g;
    g.dims = {kN, kN, kN};
    g.spacing_mm = Eigen::Vector3d::Constant(0.06);
    g.origin_mm = Eigen::Vector3d(-15.33, -15.33, -18.08);
    auto v = geo::make_volume(g, 0);
    if (!v) return std::nullopt;
    std::ifstream in(raw, std::ios::binary);
    in.read(reinterpret_cast<char*>(v->hu.data()), std::streamsize(v->hu.size() * 2));
    if (in.gcount() != std::streamsize(v->hu.size() * 2)) return std::nullopt;
    checksum = 0;
    for (std::int16_t x : v->hu) checksum += x;
    return std::move(*v);
}

/// Our writer's synthetic stand-in: a bright ball in soft tissue.
geo::Volume synthetic_volume() {
    geo::VoxelGrid g;
    g.dims = {kN, kN, kN};
    g.spacing_mm = Eigen::Vector3d::Constant(0.06);
    auto v = geo::make_volume(g, 40);
    for (int k = 0; k < kN; ++k)
        for (int j = 0; j < kN; ++j)
            for (int i = 0; i < kN; ++i) {
                const int di = i - kN / 2, dj = j - kN / 2, dk = k - kN / 2;
                if (di * di + dj * dj + dk * dk < 150 * 150) v->at(i, j, k) = 1700;
            }
    return std::move(*v);
}

const Series& series() {
    static const Series chosen = [] {
        Series s;
        const char* env_dir = std::getenv("CROWNPREP_DICOM_DIR");
        s.dir = env_or("CROWNPREP_DICOM_DIR", "/tmp/peers_big/phantom_512_dicom");
        const fs::path raw = env_or("CROWNPREP_PHANTOM_RAW", "/tmp/peers_big/phantom_512.raw");
        auto phantom = read_raw_phantom(raw, s.raw_checksum);
        if (count_dcm(s.dir) == std::size_t(kN)) {
            s.label = "series " + s.dir.filename().string();
            return s;
        }
        if (phantom) {
            if (!(env_dir && *env_dir)) s.dir = raw.parent_path() / "phantom_512_dicom_crownprep";
            s.label = "peers phantom, our writer: " + s.dir.filename().string();
            if (count_dcm(s.dir) == std::size_t(kN)) return s;
            std::fprintf(stderr, "dicom_read_bench: writing %s from %s\n", s.dir.c_str(),
                         raw.c_str());
            if (!write_series(s.dir, *phantom)) s.dir.clear();
            return s;
        }
        std::fprintf(
            stderr,
            "dicom_read_bench: no 512-slice series in %s and no %s; writing a synthetic one\n",
            s.dir.c_str(), raw.c_str());
        s.dir = fs::temp_directory_path() / "crownprep_bench_dicom_512";
        s.label = "synthetic series (our writer)";
        if (count_dcm(s.dir) != std::size_t(kN) && !write_series(s.dir, synthetic_volume()))
            s.dir.clear();
        return s;
    }();
    return chosen;
}

void BM_ReadDicomSeries512(benchmark::State& state) {
    const Series& s = series();
    if (s.dir.empty()) {
        state.SkipWithError("no series to read");
        return;
    }
    geo::DicomReadOptions opt;
    opt.threads = int(state.range(0));
    {  // warm the page cache, untimed
        auto v = geo::read_dicom_series(s.dir, nullptr, opt);
        if (!v) {
            state.SkipWithError(v.error().message.c_str());
            return;
        }
    }
    long long checksum = 0;
    std::size_t voxels = 0;
    for (auto _ : state) {
        auto v = geo::read_dicom_series(s.dir, nullptr, opt);
        if (!v) {
            state.SkipWithError(v.error().message.c_str());
            break;
        }
        state.PauseTiming();
        checksum = 0;
        for (std::int16_t x : v->hu) checksum += x;
        voxels = v->num_voxels();
        state.ResumeTiming();
    }
    state.counters["slices"] = double(voxels / (std::size_t(kN) * kN));
    state.counters["MB_per_s"] =
        benchmark::Counter(double(voxels) * 2e-6, benchmark::Counter::kIsIterationInvariantRate);
    if (s.raw_checksum != 0) state.counters["checksum_ok"] = checksum == s.raw_checksum ? 1 : 0;
    state.SetLabel(s.label);
}

// The reference: a plain gdcm::ImageReader loop over the sorted files into one preallocated
// buffer, as the peers' dicom_read times it (no ordering by position, no checks, no HU
// conversion, no allocation of the volume), i.e. GDCM's own floor for this series.
void BM_GdcmImageReaderLoop512(benchmark::State& state) {
    const Series& s = series();
    if (s.dir.empty()) {
        state.SkipWithError("no series to read");
        return;
    }
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(s.dir))
        if (e.path().extension() == ".dcm") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::vector<std::int16_t> volume(files.size() * std::size_t(kN) * kN);
    auto read_all = [&]() -> bool {
        std::size_t offset = 0;
        for (const auto& f : files) {
            gdcm::ImageReader reader;
            reader.SetFileName(f.c_str());
            if (!reader.Read()) return false;
            const gdcm::Image& image = reader.GetImage();
            const std::size_t bytes = image.GetBufferLength();
            if (offset + bytes / 2 > volume.size()) return false;
            image.GetBuffer(reinterpret_cast<char*>(volume.data() + offset));
            offset += bytes / 2;
        }
        return true;
    };
    if (!read_all()) {  // warm the page cache, untimed
        state.SkipWithError("gdcm::ImageReader failed");
        return;
    }
    for (auto _ : state) {
        if (!read_all()) {
            state.SkipWithError("gdcm::ImageReader failed");
            break;
        }
        benchmark::DoNotOptimize(volume.data());
    }
    long long checksum = 0;
    for (std::int16_t x : volume) checksum += x;
    state.counters["slices"] = double(files.size());
    state.counters["MB_per_s"] = benchmark::Counter(double(volume.size()) * 2e-6,
                                                    benchmark::Counter::kIsIterationInvariantRate);
    if (s.raw_checksum != 0) state.counters["checksum_ok"] = checksum == s.raw_checksum ? 1 : 0;
    state.SetLabel(s.label);
}

BENCHMARK(BM_GdcmImageReaderLoop512)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_ReadDicomSeries512)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(0)  // all hardware threads
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
