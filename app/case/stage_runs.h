#pragma once
// The stages as typed functions: inputs in, output out, no plan. The plan's stage table
// (stages.h) captures these inputs from a case; the per-stage CLI commands build them from files.
// One implementation per stage, so the window, `crownprep run` and the stage commands cannot
// drift apart.

#include <Eigen/Geometry>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/case/frames.h"
#include "app/case/parameters.h"
#include "app/case/stage_outputs.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/design_values.h"
#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/laser_parameters.h"

namespace crownprep::app {

// [SECTION] 1 scan

struct ScanInputs {
    std::filesystem::path file;
    std::optional<Eigen::Vector3d> occlusal;  ///< the case's; unset: estimated
    bool build_tracer = true;                 ///< the margin search (margin, propose)
};
/// Reads the scan, estimates its occlusal direction, prepares the margin search.
/// Errors: as geo::read_mesh.
[[nodiscard]] geo::Result<ScanOutput> run_scan(const ScanInputs& in, const geo::Progress& progress,
                                               geo::Report& report);

// [SECTION] 2 CBCT

/// Reads a DICOM series folder or a NRRD/NIfTI file. Errors: as geo::read_volume.
[[nodiscard]] geo::Result<VolumeOutput> run_cbct(const std::filesystem::path& path,
                                                 geo::Report& report);

// [SECTION] 3 CT tooth

struct CtToothInputs {
    std::shared_ptr<const geo::Volume> volume;  ///< segment from it ...
    std::filesystem::path mesh_file;            ///< ... or read this mesh (CT frame)
    std::optional<CtPoint> seed;                ///< unset: in the largest enamel component
    ParameterValues parameters;                 ///< iso_hu, enamel_hu, ct_smooth_iterations
};
/// Segments the tooth (and keeps its pulp cavity as a separate mesh) or reads the CT mesh.
/// Errors: InvalidInput (no volume and no mesh, seed off the tooth), as geo::segment_tooth.
[[nodiscard]] geo::Result<CtToothOutput> run_ct_tooth(const CtToothInputs& in,
                                                      const geo::Progress& progress,
                                                      geo::Report& report);

// [SECTION] 4 margin and scan crown

/// Traces the closed margin through `picks` (>= 3, in order) with the scan's margin search.
/// Errors: InvalidInput (fewer than 3 picks, a pick off the scan), NotFound.
[[nodiscard]] geo::Result<MarginOutput> run_margin(geo::MarginTracer& tracer,
                                                   const std::vector<ScanPoint>& picks);
/// Proposes margin picks from curvature around the crown containing `hint` (a point on it, e.g.
/// the central fossa), for the user to accept or edit: about a dozen points on the proposed loop.
/// Errors: as geo::propose_margin.
[[nodiscard]] geo::Result<std::vector<ScanPoint>> propose_margin_picks(const ScanOutput& scan,
                                                                       const Eigen::Vector3d& hint);
/// Cuts the scan along the margin loop: the scan crown (the part away from the scan's open base)
/// and the gingiva. Errors: as geo::cut_along_polyline.
[[nodiscard]] geo::Result<ScanCrownOutput> run_scan_crown(const geo::TriMesh& scan,
                                                          const std::vector<Eigen::Vector3d>& loop);

// [SECTION] 5 registration

struct RegistrationInputs {
    MeshPtr ct_tooth;  ///< CT frame
    MeshPtr scan;      ///< the whole scan (the registration crops it: it does not need the margin)
    std::vector<CtPoint> ct_points;  ///< >= 3 pairs, or none: automatic alignment
    std::vector<ScanPoint> scan_points;
    bool record_history = true;
};
/// Landmark alignment of the pairs, then ICP of the CT tooth with the scan (or, without pairs,
/// an automatic global alignment first). Errors: InvalidInput (degenerate picks), SolverFailed.
[[nodiscard]] geo::Result<RegistrationOutput> run_registration(const RegistrationInputs& in,
                                                               const geo::Progress& progress,
                                                               geo::Report& report);

// [SECTION] 6 fusion

/// Maps the CT tooth (and pulp) into the scan frame and deforms its crown onto the scan crown.
/// Errors: as geo::fuse_ct_with_scan.
[[nodiscard]] geo::Result<FusionOutput> run_fusion(
    const geo::TriMesh& ct_tooth, const geo::TriMesh* ct_pulp, const Eigen::Isometry3d& ct_to_scan,
    const geo::TriMesh& scan_crown, const geo::Progress& progress, geo::Report& report);

// [SECTION] 7 long axis

struct AxisInputs {
    MeshPtr tooth;                    ///< the fused tooth, scan frame
    std::optional<ScanPoint> origin;  ///< unset: the crown's top along `occlusal`
    Eigen::Vector3d occlusal = Eigen::Vector3d::UnitZ();
    int layers = 20;
};
/// The long axis from geodesic layers, with the origin moved to where the axis through the
/// crown's centre leaves the crown until it settles (so it does not depend on where the origin was
/// clicked). Errors: InvalidInput (origin off the tooth), SolverFailed.
[[nodiscard]] geo::Result<AxisOutput> run_axis(const AxisInputs& in, const geo::Progress& progress,
                                               geo::Report& report);

// [SECTION] 8 clinical crown

/// Cuts the tooth along the margin: the crown (the occlusal side) and the root.
[[nodiscard]] geo::Result<ClinicalCrownOutput> run_clinical_crown(
    const geo::TriMesh& tooth, const std::vector<Eigen::Vector3d>& loop,
    const Eigen::Vector3d& occlusal);

// [SECTION] 9 preparation

struct PreparationInputs {
    MeshPtr tooth;  ///< the fused tooth (closed), scan frame
    MeshPtr pulp;   ///< may be null
    std::vector<Eigen::Vector3d> margin;
    geo::Axis axis;
    ParameterValues parameters;  ///< the design parameters (parameters.h, stage Preparation)
    bool maps = true;            ///< the reduction-thickness and undercut maps
};
/// The parametric preparation (geometry/prep). Reuses the designer of the last call when the
/// tooth, pulp, margin and axis are the same (the live slider path: only design() runs).
/// Errors: as geo::PreparationDesigner (InvalidInput with the reason and the place).
[[nodiscard]] geo::Result<PreparationOutput> run_preparation(const PreparationInputs& in,
                                                             const geo::Progress& progress,
                                                             geo::Report& report);
/// design.json: the parameters used (the three DESIGN.json keys at the top level, so the file
/// feeds `evaluate --design`), the design's own figures and the pulp clearance.
nlohmann::json design_json(const PreparationOutput& prep, const ParameterValues& parameters);

// [SECTION] 10 evaluation

struct EvaluationInputs {
    MeshPtr original;  ///< the tooth before preparation (closed)
    MeshPtr prepared;
    MeshPtr pulp;                      ///< may be null
    std::optional<geo::Axis> axis;     ///< unset: the evaluator finds it from the inner margin
    geo::DesignValues design_targets;  ///< what the preparation was asked to be (any may be unset)
};
/// Measures the preparation independently of how it was made (geometry/evaluate).
/// Errors: as geo::PreparationEvaluator.
[[nodiscard]] geo::Result<EvaluationOutput> run_evaluation(const EvaluationInputs& in,
                                                           const geo::Progress& progress,
                                                           geo::Report& report);
/// The three parameters of an evaluation's metrics (occlusal_reduction_mm, shoulder_width_mm,
/// convergence_deg), each without its per-sample values: what run.json and ablation.json show.
nlohmann::json evaluation_summary(const nlohmann::json& metrics);

// [SECTION] 11 laser path

struct LaserPathInputs {
    MeshPtr original;
    MeshPtr prepared;
    MeshPtr enamel;  ///< the enamel from the CBCT (scan frame); null: the fixed enamel thickness
    geo::Axis axis;
    ParameterValues parameters;  ///< laser_* (stage LaserPath)
};
/// The laser job (geometry/laser): layers, contour and hatch passes, time estimate. Reuses the
/// planner's tooth model when the meshes and the axis are the same (laser sliders).
/// Errors: as geo::LaserPlanner.
[[nodiscard]] geo::Result<LaserPathOutput> run_laser_path(const LaserPathInputs& in,
                                                          const geo::Progress& progress,
                                                          geo::Report& report);
/// The path's laser parameters from the parameter table (um to mm, kHz).
geo::LaserParameters laser_parameters(const ParameterValues& values);

// [SECTION] 12 ablation

struct AblationInputs {
    MeshPtr original;
    std::shared_ptr<const geo::LaserPath> path;
    MeshPtr design;  ///< may be null: no residual / over-ablation figures
    MeshPtr enamel;  ///< the enamel from the CBCT (scan frame); null: the fixed enamel thickness
    double voxel_mm = 0.02;
    double noise_mm = 0;  ///< robot position sigma; the focus sigma is twice it (published ratio)
    /// With a design: the result is also measured by the evaluator (about this axis, against
    /// these targets), before = the tooth as the simulator holds it before the first pass.
    std::optional<geo::Axis> axis;
    geo::DesignValues design_targets;
};
/// Simulates the whole job (geometry/laser/ablation_simulator.h) and compares it with the design:
/// residual and over-ablation, and the result measured like a preparation ("measured" in the
/// report: the evaluator's three parameters; {"error": why} where it finds no preparation).
/// Errors: as geo::AblationSimulator.
[[nodiscard]] geo::Result<AblationOutput> run_ablation(const AblationInputs& in,
                                                       const geo::Progress& progress,
                                                       geo::Report& report);
/// The robot noise for `noise_mm` (none at 0).
std::optional<geo::RobotNoise> robot_noise(double noise_mm);

}  // namespace crownprep::app
