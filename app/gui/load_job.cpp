#include "app/gui/load_job.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "app/case/pipeline.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include "geometry/io/mesh_io.h"
#include "render/render_scene.h"

namespace crownprep::gui {

namespace fs = std::filesystem;

namespace {
constexpr const char* kTruthName = "tooth (truth)";
}  // namespace

// [SECTION] LoadJob

bool LoadJob::start(std::string title, LoadWork work) {
    if (running_.load()) return false;
    if (thread_.joinable()) thread_.join();
    {
        std::lock_guard lock(mutex_);
        result_.reset();
        phase_ = "starting";
    }
    title_ = std::move(title);
    cancel_.store(false);
    progress_.store(0.0f);
    running_.store(true);
    thread_ = std::jthread([this, work = std::move(work)] {
        geo::Progress progress;
        progress.cancel = &cancel_;
        progress.on_progress = [this](double f, std::string_view phase) {
            progress_.store(static_cast<float>(std::clamp(f, 0.0, 1.0)));
            if (!phase.empty()) {
                std::lock_guard lock(mutex_);
                phase_ = std::string(phase);
            }
        };
        std::optional<geo::Result<LoadOutcome>> r;
        try {
            r.emplace(work(progress));
        } catch (const std::exception& e) {  // a worker must never take the app down
            r.emplace(
                geo::make_error(geo::ErrorCode::Internal, std::string("load failed: ") + e.what()));
        }
        {
            std::lock_guard lock(mutex_);
            result_ = std::move(r);
        }
        running_.store(false);
    });
    return true;
}

bool LoadJob::has_result() const {
    std::lock_guard lock(mutex_);
    return result_.has_value();
}

std::optional<geo::Result<LoadOutcome>> LoadJob::take_result() {
    std::lock_guard lock(mutex_);
    auto r = std::move(result_);
    result_.reset();
    return r;
}

void LoadJob::cancel_and_join() {
    cancel_.store(true);
    if (thread_.joinable()) thread_.join();
}

std::string LoadJob::phase() const {
    std::lock_guard lock(mutex_);
    return phase_;
}

// [SECTION] Reading and preparing meshes

bool is_cbct_path(const fs::path& p) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
        // A DICOM folder: any DICOM file among its first entries (a DICOMDIR included).
        int seen = 0;
        for (const auto& e : fs::directory_iterator(p, ec)) {
            if (e.is_regular_file(ec) && geo::looks_like_dicom(e.path())) return true;
            if (++seen >= 64) break;
        }
        return false;
    }
    return geo::is_volume_file(p) || (fs::is_regular_file(p, ec) && geo::looks_like_dicom(p));
}

bool is_case_file(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    return ext == ".json";
}

namespace {

enum class Role { Auto, SoftTissue, Tooth };

struct Input {
    fs::path path;
    Role role = Role::Auto;
    std::string name;  ///< overrides the file's object names when set
};

bool looks_like_soft_tissue(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    for (const char* key : {"scan", "gingiva", "gum", "jaw", "model", "arch"})
        if (name.find(key) != std::string::npos) return true;
    return false;
}

bool looks_like_model_scan(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    for (const char* key : {"scan", "model", "arch"})
        if (name.find(key) != std::string::npos) return true;
    return false;
}

float linear_to_srgb(float c) {
    c = std::clamp(c, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

}  // namespace

geo::Result<LoadOutcome> load_paths(const std::vector<fs::path>& paths,
                                    const geo::Progress& progress) {
    if (paths.empty())
        return geo::make_error(geo::ErrorCode::InvalidInput, "nothing to open: no path given");
    LoadOutcome out;
    std::vector<Input> inputs;
    if (paths.size() == 1 && is_cbct_path(paths[0])) {
        // A CBCT on its own (a DICOM file or folder under any name, NRRD, NIfTI): a new, unsaved
        // case with it as its CBCT; the CBCT tool reads it and shows its slices.
        progress.report(0.0, "reading the CBCT's header");
        std::error_code ec;
        app::Case c;
        c.name = "CBCT " + paths[0].filename().string();
        c.inputs.cbct = fs::absolute(paths[0], ec).lexically_normal();
        c.view.tool = "cbct";
        out.plan = app::Plan(std::move(c));
        out.label = "CBCT '" + paths[0].filename().string() + "' (a new case: Save As to keep it)";
        return out;
    }
    if (paths.size() == 1 && is_case_file(paths[0])) {
        progress.report(0.0, "reading case");
        std::vector<std::string> warnings;
        auto plan = app::open_plan(paths[0], &warnings);
        if (!plan) return plan.error();
        for (auto& w : warnings) out.report.warn(std::move(w));
        out.case_file = paths[0];
        out.label = "case '" + plan->doc().name + "'";
        fs::path truth = paths[0].parent_path() / "tooth_truth.stl";
        std::error_code ec;
        if (fs::exists(truth, ec)) inputs.push_back({truth, Role::Tooth, kTruthName});
        out.plan = std::move(*plan);
    } else {
        for (const auto& p : paths) {
            if (is_case_file(p))
                return geo::make_error(
                    geo::ErrorCode::InvalidInput,
                    p.string() + ": open a case file on its own, not with meshes");
            inputs.push_back({p, Role::Auto, {}});
        }
        out.replace_scene = false;
        out.label = paths.size() == 1 ? paths[0].filename().string()
                                      : std::to_string(paths.size()) + " mesh files";
    }

    const double share = 1.0 / static_cast<double>(std::max<std::size_t>(inputs.size(), 1));
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const Input& in = inputs[i];
        const double base = share * static_cast<double>(i);
        if (progress.cancelled())
            return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
        progress.report(base, "reading " + in.path.filename().string());
        auto scene = geo::read_scene(in.path, &out.report);
        if (!scene) return scene.error();
        const std::size_t n_obj = scene->size();
        for (std::size_t k = 0; k < n_obj; ++k) {
            auto& so = (*scene)[k];
            if (progress.cancelled())
                return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
            LoadedObject obj;
            obj.source = in.path;
            obj.name = in.name.empty() ? so.name : (n_obj > 1 ? in.name + " " + so.name : in.name);
            if (obj.name.empty()) obj.name = in.path.stem().string();
            obj.is_soft_tissue = in.role == Role::SoftTissue ||
                                 (in.role == Role::Auto && looks_like_soft_tissue(obj.name));
            const bool default_grey = std::abs(so.rgba[0] - 0.85f) < 1e-3f &&
                                      std::abs(so.rgba[1] - 0.85f) < 1e-3f &&
                                      std::abs(so.rgba[2] - 0.85f) < 1e-3f;
            if (obj.is_soft_tissue)
                obj.color =
                    looks_like_model_scan(obj.name) ? render::kModelStone : render::kGumPink;
            else if (in.role == Role::Auto && !default_grey)
                obj.color = {linear_to_srgb(so.rgba[0]), linear_to_srgb(so.rgba[1]),
                             linear_to_srgb(so.rgba[2])};
            else
                obj.color = render::kEnamelIvory;

            const double sub = share / static_cast<double>(n_obj);
            const double at = base + sub * static_cast<double>(k);
            progress.report(at + 0.5 * sub, "indexing " + obj.name);
            auto mesh = std::make_shared<const geo::TriMesh>(std::move(so.mesh));
            obj.display = make_display_mesh(*mesh);
            obj.mesh = std::move(mesh);
            out.objects.push_back(std::move(obj));
        }
    }
    progress.report(1.0, "done");
    return out;
}

}  // namespace crownprep::gui
