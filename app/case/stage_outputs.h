#pragma once
// The typed outputs of the plan's stages (app/case/stage_id.h). Immutable once stored: the plan,
// the undo history and a running job share them by pointer, never by copy. Frames: as the member
// names say; everything not marked CT is in the scan frame (app/case/frames.h).

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstdint>

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "app/case/frames.h"
#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {
class MarginTracer;
struct PreparationDesign;
struct Evaluation;
struct LaserPath;
struct PathTotals;
struct AblationMetrics;
}

namespace crownprep::app {

using MeshPtr = std::shared_ptr<const geo::TriMesh>;

struct ScanOutput {
    MeshPtr mesh;
    Eigen::Vector3d occlusal = Eigen::Vector3d::UnitZ();  ///< unit; the case's, or estimated
    bool occlusal_estimated = false;
    double occlusal_confidence = 1.0;  ///< 0..1 (estimate only)
    std::string occlusal_method;
    /// The margin search on this scan (curvature, adjacency). Mutable and not thread-safe: used
    /// by one thread at a time (the window's UI thread, or the CLI).
    std::shared_ptr<geo::MarginTracer> tracer;
};

struct VolumeOutput {
    std::shared_ptr<const geo::Volume> volume;  ///< CT frame
};

struct CtToothOutput {
    MeshPtr tooth;           ///< closed outer surface, CT frame
    MeshPtr pulp;            ///< the pulp cavity (closed, inside the tooth), CT frame; may be null
    /// The enamel (closed, in the tooth) from the CBCT at enamel_hu, CT frame; null when the tooth
    /// came from a mesh file or the CBCT shows no enamel (the laser then assumes a fixed thickness).
    MeshPtr enamel;
    CtPoint seed;            ///< where the segmentation started
    bool seed_automatic = false;
    std::string seed_from = "user";  ///< "user", or automatic: "enamel" / "iso" (brightest part)
    bool from_file = false;  ///< read from inputs.ct_mesh instead of segmented
};

struct MarginOutput {
    std::vector<Eigen::Vector3d> loop;  ///< closed, ~0.15 mm spacing, on the scan
    double length_mm = 0;
};

struct ScanCrownOutput {
    MeshPtr crown;    ///< the scan above the margin
    MeshPtr gingiva;  ///< the rest of the scan
};

struct RegistrationOutput {
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();
    double rms_mm = 0, overlap = 0, normal_offset_mm = 0;
    int iterations = 0;
    bool converged = false;
    bool automatic = false;  ///< found without picks
    double score = 1.0;      ///< 0..1 trust (overlap and rms); below 0.5 the user should check
    bool confident = true;   ///< automatic: the search's best clearly beat the other basins
    double landmark_rms_mm = 0;
    std::vector<double> landmark_residuals_mm;
    /// Every ICP iterate (CT -> scan), initial first and the result last: the animated replay.
    std::vector<Eigen::Isometry3d> history;
};

struct FusionOutput {
    MeshPtr tooth;  ///< the fused tooth: scan crown on CT roots (or inputs.tooth)
    MeshPtr pulp;   ///< the CT pulp mapped into the scan frame; may be null
    MeshPtr enamel; ///< the CT enamel mapped into the scan frame; may be null
    bool from_file = false;
    double crown_mean_distance_mm = 0, crown_max_distance_mm = 0;
    std::size_t constrained = 0, anchored = 0, flipped_faces = 0;
};

struct AxisOutput {
    geo::Axis axis;                              ///< origin on the line, direction occlusal
    ScanPoint origin_pick;                       ///< the origin the user picked
    ScanPoint origin_used;                       ///< where the geodesic origin settled
    std::vector<Eigen::Vector3d> layer_centres;  ///< of the last iteration
    std::vector<float> layer_field;  ///< per fused-tooth vertex: normalised geodesic distance
    int layers = 10;
    int iterations = 1;
    double rms_mm = 0;
};

struct ClinicalCrownOutput {
    MeshPtr crown;  ///< the fused tooth above the margin
    MeshPtr root;   ///< below it
};

struct PreparationOutput {
    std::shared_ptr<const geo::PreparationDesign> design;  ///< regions, loops, figures, pulp
    MeshPtr tooth;  ///< the prepared tooth (closed; root unchanged), scan frame
    /// Per vertex of `tooth`: distance to the original surface (mm), the reduction thickness;
    /// kNoReduction where the surface is untouched (the root). Empty when not computed.
    std::vector<float> thickness_mm;
    /// Per vertex: 1 where a prepared face around it looks away from the insertion direction (the
    /// axis, occlusal): a crown could not be seated over it. Empty when not computed.
    std::vector<float> undercut;
    double undercut_area_mm2 = 0;
    double min_thickness_mm = 0;  ///< over the prepared surface (the thinnest reduction)
    /// design.json as read back with a saved case (design is null then): written again as is.
    nlohmann::json saved_design_json;
    static constexpr float kNoReduction = 1e30f;
};

struct EvaluationOutput {
    /// The full evaluation (sections, samples, maps); null when read back from evaluation.json.
    std::shared_ptr<const geo::Evaluation> evaluation;
    nlohmann::json metrics;  ///< the METRICS.json document (evaluation.json)
};

struct LaserPathOutput {
    std::shared_ptr<const geo::LaserPath> path;  ///< layers, polylines, time model (scan frame)
    double time_s = 0, length_mm = 0, volume_mm3 = 0;
    std::uint64_t pulses = 0;
    int layers = 0;
    double tilt_deg = 0, unreachable_mm3 = 0;
    bool enamel_from_cbct = false;  ///< the CBCT's enamel, else the fixed enamel thickness
    /// Finishing jobs appended to the main one (laser_finish_rounds), planned from the simulated
    /// scan of the result (path->finishing_starts); their layers follow the main job's.
    int finishing_jobs() const;
    int main_layers() const;
};

struct AblationOutput {
    MeshPtr surface;         ///< the simulated result (closed), scan frame
    nlohmann::json report;   ///< REPORT.json (ablation.json)
};

/// One stored stage output of any type (empty: not computed).
using StageValue =
    std::variant<std::monostate, std::shared_ptr<const ScanOutput>,
                 std::shared_ptr<const VolumeOutput>, std::shared_ptr<const CtToothOutput>,
                 std::shared_ptr<const MarginOutput>, std::shared_ptr<const ScanCrownOutput>,
                 std::shared_ptr<const RegistrationOutput>, std::shared_ptr<const FusionOutput>,
                 std::shared_ptr<const AxisOutput>, std::shared_ptr<const ClinicalCrownOutput>,
                 std::shared_ptr<const PreparationOutput>, std::shared_ptr<const EvaluationOutput>,
                 std::shared_ptr<const LaserPathOutput>, std::shared_ptr<const AblationOutput>>;

}  // namespace crownprep::app
