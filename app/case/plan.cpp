#include "app/case/plan.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <chrono>
#include <fstream>

#include "app/case/stages.h"

namespace crownprep::app {

namespace fs = std::filesystem;

namespace {

std::atomic<std::uint64_t> g_next_revision{1};

ContentId hash_u64(std::uint64_t v, ContentId seed) { return hash_bytes(&v, sizeof v, seed); }

template <Frame F>
ContentId hash_framed(const std::vector<FramedPoint<F>>& pts, ContentId seed) {
    seed = hash_u64(pts.size(), seed);
    for (const auto& p : pts) seed = hash_bytes(p.mm.data(), 3 * sizeof(double), seed);
    return seed;
}

template <Frame F>
ContentId hash_optional(const std::optional<FramedPoint<F>>& p, ContentId seed) {
    if (!p) return hash_u64(0, seed);
    return hash_bytes(p->mm.data(), 3 * sizeof(double), hash_u64(1, seed));
}

/// Hash of a file's bytes, 8 at a time (a changed or replaced file is a new input; a case
/// folder moved elsewhere keeps its ids).
ContentId hash_file_content(const fs::path& p, ContentId h) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    if (!f) return hash_u64(0xdead, h);
    std::vector<std::uint64_t> buf(1 << 16);
    std::size_t got = 0;
    while ((got = std::fread(buf.data(), 1, buf.size() * 8, f)) > 0) {
        const std::size_t words = got / 8;
        for (std::size_t i = 0; i < words; ++i) h = (h ^ buf[i]) * 0x100000001b3ull;
        h = hash_bytes(reinterpret_cast<const unsigned char*>(buf.data()) + 8 * words, got % 8, h);
    }
    std::fclose(f);
    return h;
}

Eigen::Vector3d vec3(const nlohmann::json& j) {
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

}  // namespace

ContentId hash_bytes(const void* data, std::size_t size, ContentId seed) {
    const auto* b = static_cast<const unsigned char*>(data);
    ContentId h = seed;
    for (std::size_t i = 0; i < size; ++i) {
        h ^= b[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

ContentId hash_text(std::string_view text, ContentId seed) {
    return hash_bytes(text.data(), text.size(), seed);
}

Plan::Plan(Case doc) : doc_(std::move(doc)) { refresh_ids(); }

void Plan::set_document(Case doc) {
    doc_ = std::move(doc);
    refresh_ids();
}

ContentId Plan::file_id(const fs::path& p) const {
    if (p.empty()) return hash_u64(0, 7);
    std::error_code ec;
    std::vector<fs::path> files;
    if (fs::is_directory(p, ec)) {
        for (const auto& e : fs::directory_iterator(p, ec))
            if (e.is_regular_file(ec)) files.push_back(e.path());
        std::sort(files.begin(), files.end());
    } else {
        files.push_back(p);
    }
    ContentId h = hash_u64(files.size(), 7);
    for (const auto& f : files) {
        const auto size = fs::file_size(f, ec);
        const auto time = fs::last_write_time(f, ec).time_since_epoch().count();
        const std::string key = f.string() + "|" + std::to_string(size) + "|" + std::to_string(time);
        auto it = file_hashes_.find(key);
        if (it == file_hashes_.end())
            it = file_hashes_.emplace(key, hash_file_content(f, hash_u64(size, 11))).first;
        h = hash_u64(it->second, h);
    }
    return h;
}

void Plan::refresh_ids() {
    const auto& in = doc_.inputs;
    const auto& pk = doc_.picks;
    auto at = [&](DocPart p) -> ContentId& { return part_ids_[static_cast<std::size_t>(p)]; };
    at(DocPart::ScanFile) = file_id(in.scan);
    at(DocPart::CbctFile) = file_id(in.cbct);
    at(DocPart::CtMeshFile) = file_id(in.ct_mesh);
    at(DocPart::ToothFile) = file_id(in.tooth);
    at(DocPart::RegistrationPicks) =
        hash_framed(pk.registration_ct, hash_framed(pk.registration_scan, 1));
    at(DocPart::MarginPicks) = hash_framed(pk.margin, 2);
    at(DocPart::AxisOrigin) = hash_optional(pk.axis_origin, 3);
    at(DocPart::SegmentationSeed) = hash_optional(pk.segmentation_seed, 4);
    at(DocPart::Orientation) =
        doc_.orientation.occlusal
            ? hash_bytes(doc_.orientation.occlusal->data(), 3 * sizeof(double), 5)
            : hash_u64(0, 5);
    if (in.truth != truth_file_) {
        truth_file_ = in.truth;
        truth_.reset();
        if (!in.truth.empty())
            if (auto t = read_truth(in.truth)) truth_ = *t;
    }
}

std::vector<StageId> Plan::upstream(StageId s) const { return stage_def(s).deps(doc_).upstream; }

ContentId Plan::expected_input_id(StageId s) const {
    const StageDeps deps = stage_def(s).deps(doc_);
    ContentId h = hash_text(stage_key(s));
    for (DocPart p : deps.parts) h = hash_u64(part_id(p), h);
    for (const ParameterSpec& p : parameter_table())
        if (p.stage == s) {
            const double v = doc_.parameters.get(p.id);
            h = hash_bytes(&v, sizeof v, h);
        }
    for (StageId u : deps.upstream) h = hash_u64(slot(u).input_id, hash_u64(index(u) + 1, h));
    return h;
}

bool Plan::stale(StageId s) const {
    const StageSlot& sl = slot(s);
    if (sl.empty() || sl.input_id != expected_input_id(s)) return true;
    for (StageId u : upstream(s))
        if (stale(u)) return true;
    return false;
}

void Plan::store(StageId s, StageValue value, ContentId input_id, double seconds,
                 std::vector<std::string> warnings) {
    StageSlot& sl = slots_[index(s)];
    sl.value = std::move(value);
    sl.input_id = input_id;
    sl.seconds = seconds;
    sl.warnings = std::move(warnings);
    sl.revision = g_next_revision.fetch_add(1);
}

void Plan::clear(StageId s) { slots_[index(s)] = StageSlot{}; }

void Plan::restore(const PlanSnapshot& snap) {
    doc_ = snap.doc;
    slots_ = snap.slots;
    refresh_ids();
}

Frames Plan::frames() const {
    Frames f;
    if (auto r = output<RegistrationOutput>()) f.ct_to_scan = r->ct_to_scan;
    return f;
}

Eigen::Vector3d Plan::occlusal() const {
    if (doc_.orientation.occlusal) return *doc_.orientation.occlusal;
    if (auto s = output<ScanOutput>()) return s->occlusal;
    return Eigen::Vector3d::UnitZ();
}

geo::Result<CaseTruth> read_truth(const fs::path& file) {
    std::ifstream in(file);
    if (!in) return geo::make_error(geo::ErrorCode::Io, "cannot open '" + file.string() + "'");
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        CaseTruth t;
        Eigen::Matrix4d m;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) m(r, c) = j.at("ct_to_scan").at(r).at(c).get<double>();
        t.ct_to_scan.linear() = m.topLeftCorner<3, 3>();
        t.ct_to_scan.translation() = m.topRightCorner<3, 1>();
        t.axis_origin = vec3(j.at("axis").at("origin"));
        t.axis_direction = vec3(j.at("axis").at("direction")).normalized();
        for (const auto& p : j.at("margin")) t.margin.push_back(vec3(p));
        return t;
    } catch (const std::exception& e) {
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               file.string() + ": not a sample truth file (" + e.what() + ")");
    }
}

geo::Result<void> run_and_store(Plan& plan, StageRun run, const geo::Progress& progress) {
    geo::Report report;
    const auto t0 = std::chrono::steady_clock::now();
    auto value = run.work(progress, report);
    if (!value) return value.error();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (plan.expected_input_id(run.stage) != run.input_id)
        return geo::make_error(geo::ErrorCode::Cancelled,
                               std::string(stage_title(run.stage)) +
                                   ": the inputs changed while it ran; run it again");
    plan.store(run.stage, std::move(*value), run.input_id, s, report.warnings);
    return {};
}

}  // namespace crownprep::app
