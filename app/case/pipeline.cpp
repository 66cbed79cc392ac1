#include "app/case/pipeline.h"

#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>

#include "app/case/stages.h"
#include "app/case/stages/stage_common.h"
#include "geometry/io/in_flight_writes.h"

namespace crownprep::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string id_text(ContentId id) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, id);
    return buf;
}

std::optional<ContentId> id_from_text(const std::string& s) {
    if (s.size() != 16) return std::nullopt;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 16);
    if (end != s.c_str() + s.size()) return std::nullopt;
    return static_cast<ContentId>(v);
}

}  // namespace

const char* to_string(StageStatus s) {
    switch (s) {
        case StageStatus::Done: return "done";
        case StageStatus::Current: return "current";
        case StageStatus::Skipped: return "skipped";
        case StageStatus::Failed: return "failed";
    }
    return "skipped";
}

std::vector<StageReport> run_pipeline(Plan& plan, const PipelineOptions& options,
                                      const geo::Progress& progress) {
    std::vector<StageReport> reports;
    const std::size_t last = options.until ? index(*options.until) : kStageCount - 1;
    for (StageId s : all_stages()) {
        if (index(s) > last) break;
        if (progress.cancelled()) break;
        StageReport r;
        r.stage = s;
        if (!options.force && !plan.stale(s)) {
            r.status = StageStatus::Current;
            r.seconds = plan.slot(s).seconds;
            r.warnings = plan.slot(s).warnings;
            reports.push_back(std::move(r));
            continue;
        }
        auto run = stage_def(s).prepare(plan);
        if (!run) {
            r.status = StageStatus::Skipped;
            r.message = run.error().message;
            reports.push_back(std::move(r));
            continue;
        }
        if (options.on_stage) options.on_stage(s);
        geo::Progress sub;
        sub.cancel = progress.cancel;
        const double base = static_cast<double>(index(s)) / static_cast<double>(last + 1);
        const double share = 1.0 / static_cast<double>(last + 1);
        sub.on_progress = [&](double f, std::string_view phase) {
            progress.report(base + share * f, phase);
        };
        const auto t0 = std::chrono::steady_clock::now();
        auto ok = run_and_store(plan, std::move(*run), sub);
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!ok) {
            r.status = StageStatus::Failed;
            r.message = ok.error().message;
        } else {
            r.status = StageStatus::Done;
            r.warnings = plan.slot(s).warnings;
        }
        reports.push_back(std::move(r));
    }
    return reports;
}

json results_manifest(const Plan& plan, const std::vector<StageReport>& reports,
                      const std::vector<std::vector<std::string>>& files) {
    json stages = json::object();
    for (StageId s : all_stages()) {
        json e;
        const StageSlot& slot = plan.slot(s);
        const StageReport* rep = nullptr;
        for (const auto& r : reports)
            if (r.stage == s) rep = &r;
        if (slot.empty() && !rep) continue;
        if (rep) {
            e["status"] = to_string(rep->status);
            if (!rep->message.empty()) e["message"] = rep->message;
            e["seconds"] = rep->seconds;
        } else {
            e["status"] = plan.stale(s) ? "stale" : "current";
            e["seconds"] = slot.seconds;
        }
        if (!slot.empty()) {
            e["stale"] = plan.stale(s);
            e["input_id"] = id_text(slot.input_id);
            e["figures"] = stage_def(s).figures(plan);
            e["warnings"] = slot.warnings;
            e["files"] = files[index(s)];
        }
        stages[stage_key(s)] = e;
    }
    return {{"format", "crownprep-results"}, {"version", 1}, {"case", plan.doc().name},
            {"stages", stages}};
}

geo::Result<void> write_results(const Plan& plan, const fs::path& dir_in,
                                const std::vector<StageReport>& reports) {
    std::error_code ec;
    const fs::path dir = fs::absolute(dir_in, ec).lexically_normal();
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir, ec))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   "'" + dir.string() + "' exists and is not a folder");
        const bool empty = fs::is_empty(dir, ec);
        if (!empty && !fs::exists(dir / "run.json", ec))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   "'" + dir.string() +
                                       "' is a folder of other files (no run.json): give an "
                                       "empty or new folder for the results");
    }
    fs::path tmp = dir;
    tmp += ".partial-" + std::to_string(::getpid());
    const geo::InFlightPath in_flight(tmp);
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec)
        return geo::make_error(geo::ErrorCode::Io,
                               "cannot create '" + tmp.string() + "': " + ec.message());
    auto fail = [&](const geo::Error& e) -> geo::Result<void> {
        std::error_code ignore;
        fs::remove_all(tmp, ignore);
        return e;
    };
    std::vector<std::vector<std::string>> files(kStageCount);
    for (StageId s : all_stages()) {
        if (!plan.has(s)) continue;
        if (auto w = stage_def(s).write(plan, tmp, files[index(s)]); !w) return fail(w.error());
    }
    if (auto w = stages::write_json_file(tmp / "run.json", results_manifest(plan, reports, files)); !w)
        return fail(w.error());
    // Swap: the old results move aside, the new ones into place, the old ones go.
    fs::path old = dir;
    old += ".old-" + std::to_string(::getpid());
    const auto placing = geo::lock_placement();  // no stop between the renames
    const bool had = fs::exists(dir, ec);
    if (had) {
        fs::rename(dir, old, ec);
        if (ec)
            return fail(geo::make_error(geo::ErrorCode::Io, "cannot replace '" + dir.string() +
                                                                "': " + ec.message()));
    }
    fs::create_directories(dir.parent_path(), ec);
    fs::rename(tmp, dir, ec);
    if (ec) {
        std::error_code ignore;
        if (had) fs::rename(old, dir, ignore);
        return fail(geo::make_error(geo::ErrorCode::Io,
                                    "cannot move the results into '" + dir.string() + "'"));
    }
    if (had) fs::remove_all(old, ec);
    // What saves killed half-way left beside it (their new results or their old ones): the
    // results in place are whole now, so the leftovers go.
    const std::string stem = dir.filename().string();
    for (const auto& e : fs::directory_iterator(dir.parent_path(), ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind(stem + ".partial-", 0) == 0 || name.rfind(stem + ".old-", 0) == 0) {
            std::error_code ignore;
            fs::remove_all(e.path(), ignore);
        }
    }
    return {};
}

geo::Result<void> read_results(Plan& plan, const fs::path& dir, std::vector<std::string>* warnings) {
    std::error_code ec;
    fs::path from = dir;
    if (!fs::exists(from / "run.json", ec)) {
        // A save killed between its two renames leaves the old results aside: use them.
        for (const auto& e : fs::directory_iterator(dir.parent_path(), ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind(dir.filename().string() + ".old-", 0) == 0 &&
                fs::exists(e.path() / "run.json", ec))
                from = e.path();
        }
    }
    auto manifest = stages::read_json_file(from / "run.json");
    if (!manifest) return manifest.error();
    if (manifest->value("format", "") != "crownprep-results" || !(*manifest)["stages"].is_object())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               (from / "run.json").string() + ": not a crownprep results file");
    for (StageId s : all_stages()) {
        const json& st = (*manifest)["stages"];
        if (!st.contains(stage_key(s))) continue;
        const json& e = st[stage_key(s)];
        if (!e.is_object() || !e.contains("input_id") || !e["input_id"].is_string()) continue;
        auto id = id_from_text(e["input_id"].get<std::string>());
        if (!id) continue;
        auto value = stage_def(s).read(plan, from);
        if (!value) {
            if (value.error().code != geo::ErrorCode::Unsupported && warnings)
                warnings->push_back(std::string(stage_title(s)) + ": saved result not read (" +
                                    value.error().message + ")");
            continue;
        }
        std::vector<std::string> w;
        if (e.contains("warnings") && e["warnings"].is_array())
            for (const auto& x : e["warnings"])
                if (x.is_string()) w.push_back(x.get<std::string>());
        plan.store(s, std::move(*value), *id, e.value("seconds", 0.0), std::move(w));
    }
    return {};
}

geo::Result<void> save_plan(const Plan& plan, const fs::path& case_file) {
    if (auto w = write_results(plan, plan.doc().outputs.dir); !w) return w;
    return save_case(plan.doc(), case_file);
}

geo::Result<Plan> open_plan(const fs::path& case_file, std::vector<std::string>* warnings) {
    auto c = load_case(case_file);
    if (!c) return c.error();
    Plan plan(std::move(*c));
    std::error_code ec;
    const fs::path dir = plan.doc().outputs.dir;
    if (fs::exists(dir / "run.json", ec)) {
        if (auto r = read_results(plan, dir, warnings); !r && warnings)
            warnings->push_back("saved results not read: " + r.error().message);
    }
    return plan;
}

}  // namespace crownprep::app
