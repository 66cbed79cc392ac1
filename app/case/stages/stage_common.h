#pragma once
// What the stage files share: result-file helpers, JSON of points and matrices, "not yet" errors.
// Internal to app/case/stages/.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

#include "app/case/stages.h"
#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/design_values.h"

namespace crownprep::app::stages {

namespace fs = std::filesystem;
using nlohmann::json;

/// "Stage X needs Y first: do Z" (NotFound: the stage cannot run yet).
inline geo::Error needs(StageId s, const std::string& what) {
    return geo::make_error(geo::ErrorCode::NotFound, std::string(stage_title(s)) + ": " + what);
}

/// The output of upstream stage T, or the "run it first" error.
template <class T>
geo::Result<std::shared_ptr<const T>> need_output(const Plan& plan, StageId self, StageId up) {
    auto p = plan.output<T>();
    if (!p) return needs(self, std::string("no ") + stage_title(up) + " yet: compute it first");
    return p;
}

inline json point_json(const Eigen::Vector3d& p) {
    return json::array({p.x(), p.y(), p.z()});
}
json points_json(const std::vector<Eigen::Vector3d>& pts);
json matrix_json(const Eigen::Matrix4d& m);
geo::Result<Eigen::Vector3d> point_from_json(const json& j, const std::string& what);
geo::Result<std::vector<Eigen::Vector3d>> points_from_json(const json& j, const std::string& what);
/// A rigid 4x4 row-major matrix. Errors: InvalidInput naming `what` (not 4x4, not finite, not a
/// rotation + translation).
geo::Result<Eigen::Isometry3d> isometry_from_json(const json& j, const std::string& what);

/// Reads and parses a JSON file (at most 256 MiB). Errors: Io, InvalidInput naming the file.
geo::Result<json> read_json_file(const fs::path& file);
/// Writes `j` (indented) atomically. Errors: Io.
geo::Result<void> write_json_file(const fs::path& file, const json& j);

/// A MARGIN.json file ({"points": [[x,y,z], ...]}, >= 3 points). Errors: Io, InvalidInput.
geo::Result<std::vector<Eigen::Vector3d>> read_margin_file(const fs::path& file);
/// An AXIS.json file ({"origin": [..], "direction": [..]}; the direction normalised).
/// Errors: Io, InvalidInput (missing, non-finite or zero direction).
geo::Result<geo::Axis> read_axis_file(const fs::path& file);
/// A TRANSFORM.json file ({"matrix": 4x4 rigid, row-major}, as `register` writes it).
/// Errors: Io, InvalidInput (not an object, see isometry_from_json).
geo::Result<Eigen::Isometry3d> read_transform_file(const fs::path& file);

/// Writes a mesh result (binary STL) as dir/name and lists it. Errors: Io.
geo::Result<void> write_mesh_result(const fs::path& dir, const std::string& name,
                                    const geo::TriMesh& mesh, std::vector<std::string>& files);
/// Reads a mesh result written by write_mesh_result. Errors: Io, InvalidInput.
geo::Result<MeshPtr> read_mesh_result(const fs::path& dir, const std::string& name);

/// The stored output of stage T (or null) of a plan, for figures/write.
template <class T>
std::shared_ptr<const T> stored(const Plan& plan) {
    return plan.output<T>();
}

/// The precomputation (a registrar, a planner) made for the last inputs, kept while the inputs
/// stay the same: a stage re-run by a slider or a re-pick reuses it. `Key` holds the inputs'
/// shared pointers (so they cannot be freed and their addresses reused) and compares with ==.
/// The value must be const-safe to share between threads; `make` runs under the lock.
template <class Key, class T>
class LastPrecomputed {
  public:
    template <class Make>
    geo::Result<std::shared_ptr<const T>> get(const Key& key, Make&& make) {
        std::lock_guard lock(mutex_);
        if (value_ && key_ == key) return value_;
        geo::Result<T> made = make();
        if (!made) return made.error();
        value_ = std::make_shared<const T>(std::move(*made));
        key_ = key;
        return value_;
    }

  private:
    std::mutex mutex_;
    Key key_{};
    std::shared_ptr<const T> value_;
};

/// The parameters of a document as the stages read them.
inline double param(const Plan& plan, ParamId id) {
    return plan.doc().parameters.get(id);
}

/// The design's three targets as the case sets them (what the evaluator compares against).
inline geo::DesignValues design_targets(const Plan& plan) {
    geo::DesignValues d;
    d.occlusal_reduction_mm = param(plan, ParamId::OcclusalReductionMm);
    d.shoulder_width_mm = param(plan, ParamId::ShoulderWidthMm);
    d.convergence_rad = param(plan, ParamId::ConvergenceDeg) * std::numbers::pi / 180.0;
    return d;
}

}  // namespace crownprep::app::stages
