#include "app/gui/load_job.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "app/case/case_file.h"
#include "geometry/volume/volume_file.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include "geometry/io/mesh_io.h"
#include "render/render_scene.h"

namespace crownprep::gui {

namespace fs = std::filesystem;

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
            r.emplace(geo::make_error(geo::ErrorCode::Internal, std::string("load failed: ") + e.what()));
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

bool is_case_file(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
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
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* key : {"scan", "gingiva", "gum", "jaw", "model", "arch"})
        if (name.find(key) != std::string::npos) return true;
    return false;
}

bool looks_like_model_scan(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* key : {"scan", "model", "arch"})
        if (name.find(key) != std::string::npos) return true;
    return false;
}

float linear_to_srgb(float c) {
    c = std::clamp(c, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

}  // namespace

/// Ground truth is optional: a truth.json that does not parse only loses the read-outs.
static void read_truth(const fs::path& file, LoadOutcome& out) {
    std::ifstream in(file);
    if (!in) return;
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.contains("ct_to_scan")) {
            Eigen::Matrix4d m;
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) m(r, c) = j["ct_to_scan"].at(r).at(c).get<double>();
            Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
            t.linear() = m.topLeftCorner<3, 3>();
            t.translation() = m.topRightCorner<3, 1>();
            out.truth_ct_to_scan = t;
        }
        if (j.contains("axis")) {
            const auto& d = j["axis"].at("direction");
            Eigen::Vector3d v(d.at(0).get<double>(), d.at(1).get<double>(), d.at(2).get<double>());
            if (v.norm() > 0) out.truth_axis_direction = v.normalized();
        }
    } catch (const std::exception& e) {
        out.report.warn(file.string() + ": ground truth not read (" + e.what() + ")");
    }
}

geo::Result<LoadOutcome> load_paths(const std::vector<fs::path>& paths, const geo::Progress& progress) {
    if (paths.empty()) return geo::make_error(geo::ErrorCode::InvalidInput, "nothing to open: no path given");
    LoadOutcome out;
    std::vector<Input> inputs;
    if (paths.size() == 1 && is_case_file(paths[0])) {
        progress.report(0.0, "reading case");
        auto c = app::load_case(paths[0]);
        if (!c) return c.error();
        out.case_file = paths[0];
        out.label = "case '" + c->name + "'";
        inputs.push_back({c->inputs.scan, Role::SoftTissue, "scan"});
        if (!c->inputs.ct_mesh.empty()) inputs.push_back({c->inputs.ct_mesh, Role::Tooth, "CT tooth"});
        fs::path truth = paths[0].parent_path() / "tooth_truth.stl";
        std::error_code ec;
        if (fs::exists(truth, ec)) inputs.push_back({truth, Role::Tooth, "tooth (truth)"});
        if (!c->inputs.cbct.empty()) {
            progress.report(0.02, "reading the CBCT series");
            auto volume = geo::read_volume(c->inputs.cbct, &out.report);
            // A case whose CBCT does not read still opens its meshes; the log says why.
            if (volume) out.volume = std::make_shared<geo::Volume>(std::move(*volume));
            else out.report.warn("CBCT not shown: " + volume.error().message);
        }
        if (!c->inputs.truth.empty()) read_truth(c->inputs.truth, out);
        out.case_data = *c;
    } else {
        for (const auto& p : paths) {
            if (is_case_file(p))
                return geo::make_error(geo::ErrorCode::InvalidInput,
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
        if (progress.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
        progress.report(base, "reading " + in.path.filename().string());
        auto scene = geo::read_scene(in.path, &out.report);
        if (!scene) return scene.error();
        const std::size_t n_obj = scene->size();
        for (std::size_t k = 0; k < n_obj; ++k) {
            auto& so = (*scene)[k];
            if (progress.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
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
                obj.color = looks_like_model_scan(obj.name) ? render::kModelStone : render::kGumPink;
            else if (in.role == Role::Auto && !default_grey)
                obj.color = {linear_to_srgb(so.rgba[0]), linear_to_srgb(so.rgba[1]), linear_to_srgb(so.rgba[2])};
            else obj.color = render::kEnamelIvory;

            const double sub = share / static_cast<double>(n_obj);
            const double at = base + sub * static_cast<double>(k);
            progress.report(at + 0.5 * sub, "indexing " + obj.name);
            geo::MeshArrays arrays = geo::to_arrays(so.mesh);
            obj.bvh = std::make_shared<geo::TriangleBvh>(arrays);
            if (progress.cancelled()) return geo::make_error(geo::ErrorCode::Cancelled, "loading cancelled");
            progress.report(at + 0.8 * sub, "shading " + obj.name);
            obj.gpu = render::prepare_mesh_data(arrays);
            obj.mesh = std::make_shared<geo::TriMesh>(std::move(so.mesh));
            out.objects.push_back(std::move(obj));
        }
    }
    progress.report(1.0, "done");
    return out;
}

}  // namespace crownprep::gui
