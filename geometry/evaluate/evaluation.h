#pragma once
// Evaluation: everything the preparation evaluator measured on one preparation: the paper's three
// parameters with their statistics and errors against the design, the axis and margins it found,
// the cross-sections with their feature points (for an annotated viewer), and the maps beyond the
// paper. Produced by evaluate_preparation (geometry/evaluate/preparation_evaluator.h).

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/report.h"
#include "geometry/stats/descriptive.h"

namespace crownprep::geo {

/// A measured parameter: every value, its summary, and with a design value the absolute errors.
struct ParameterStats {
    std::vector<double> values;    ///< in the parameter's unit (mm or rad)
    Summary summary;               ///< of `values`
    std::optional<double> design;  ///< the target, same unit
    std::optional<Summary> error;  ///< of |value − design|, only with a design
};

/// A straight line in a section's 2D frame: point + unit direction (u, v), mm.
struct Line2 {
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
    double rms_mm = 0.0;     ///< RMS orthogonal residual of the samples it was fitted to
    double length_mm = 0.0;  ///< arc length of the profile the fit used (0: not fitted, a fallback)
};

/// One cross-section of the preparation, perpendicular to the margin outline.
///
/// The plane passes through the outer margin point found in direction `angle_rad` about the axis
/// and contains the axis direction and the outline's outward normal there. Its 2D frame has the
/// origin at that margin point, u pointing inward (minus the outline normal, perpendicular to
/// the axis) and v along the axis (occlusal). The profile runs from the root (below the margin)
/// over the ledge and up the axial wall onto the occlusal surface, up to the axis.
struct ShoulderSection {
    double angle_rad = 0.0;  ///< direction about the axis from the reference direction
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();   ///< frame origin (mm, world)
    Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();  ///< inward, unit, ⊥ axis
    Eigen::Vector3d v_axis = Eigen::Vector3d::UnitZ();  ///< the axis direction
    std::vector<Eigen::Vector2d> profile;  ///< the prepared surface in (u, v), mm, root first
    std::vector<Eigen::Vector2d> original_profile;  ///< the original surface in the same plane
    bool valid = false;                             ///< the shoulder's features were found
    std::string note;                               ///< why not, or which fallback was used

    Line2 root_line;      ///< the unchanged surface just below the margin
    Line2 ledge_line;     ///< the shoulder ledge
    Line2 wall_line;      ///< the axial wall, oriented occlusally (direction.v > 0)
    Line2 occlusal_line;  ///< the occlusal surface next to the wall's top
    Eigen::Vector2d outer_margin = Eigen::Vector2d::Zero();       ///< root line ∩ ledge line
    Eigen::Vector2d inner_turning = Eigen::Vector2d::Zero();      ///< ledge line ∩ wall line
    Eigen::Vector2d occlusal_boundary = Eigen::Vector2d::Zero();  ///< wall line ∩ occlusal line
    /// Where the occlusal surface proper begins (after a rounded axio-occlusal line angle; at the
    /// boundary for a sharp one): the occlusal samples stay inside these points.
    Eigen::Vector2d occlusal_start = Eigen::Vector2d::Zero();

    double shoulder_width_mm =
        0.0;  ///< inner_turning.u − outer_margin.u (perpendicular to the axis)
    double wall_angle_rad = 0.0;   ///< wall line vs the axis; > 0 when the wall leans inward
    double ledge_angle_rad = 0.0;  ///< ledge line vs the plane ⊥ axis; > 0 when it rises inward
    /// Horizontal block-out the wall needs in this section to be seen along the axis (0: none).
    double undercut_mm = 0.0;
    /// How much the margin outline turns within ±1 mm of the section (rad; > 0 convex, < 0
    /// concave). At a sharp corner (concave beyond 20°, e.g. a furcation concavity of a crown cut
    /// near its cervical end, or convex beyond 70°) the width and the wall angle "perpendicular to
    /// the outline" depend on the exact section direction (noted on the section, warned for the
    /// paper's sections).
    double outline_turn_rad = 0.0;

    /// A point of the 2D frame in world coordinates (mm).
    Eigen::Vector3d to_world(const Eigen::Vector2d& uv) const {
        return origin + uv.x() * u_axis + uv.y() * v_axis;
    }
};

/// One occlusal-depth sample: a ray parallel to the axis through both occlusal surfaces.
struct OcclusalSample {
    Eigen::Vector3d prepared = Eigen::Vector3d::Zero();  ///< hit on the prepared surface (mm)
    Eigen::Vector3d original = Eigen::Vector3d::Zero();  ///< hit on the original surface (mm)
    double depth_mm = 0.0;      ///< distance between the hits along the axis (> 0: reduced)
    double thickness_mm = 0.0;  ///< distance from `prepared` to the nearest original surface point
};

/// Whether the margins close and how evenly they run.
struct MarginContinuity {
    int outer_loops = 0;           ///< border loops of the prepared region (1 for a clean margin)
    double outer_length_mm = 0.0;  ///< length of the longest one (the outer margin)
    int sections_total = 0;        ///< sections around the axis
    int sections_valid = 0;        ///< of which the shoulder was found
    bool inner_closed = false;     ///< every section found the inner margin
    double largest_gap_rad = 0.0;  ///< largest angle between consecutive valid sections
    double largest_inner_jump_mm = 0.0;  ///< largest distance between consecutive inner points
    double largest_inner_step_mm = 0.0;  ///< largest axial height step between them
    double largest_outer_step_mm = 0.0;  ///< largest axial height step between outer points
};

/// Volumes from the closed meshes (divergence theorem).
struct VolumeStats {
    double original_mm3 = 0.0;
    double prepared_mm3 = 0.0;
    double removed_mm3 = 0.0;         ///< original − prepared
    double remaining_fraction = 0.0;  ///< prepared / original
};

/// The prepared surface against the pulp (only with a pulp mesh).
struct PulpStats {
    /// Smallest distance from a prepared (changed) vertex to the pulp surface, mm; negative when
    /// the preparation cuts into the pulp (then it is minus the deepest vertex's distance).
    double min_distance_mm = 0.0;
    Eigen::Vector3d prepared_point = Eigen::Vector3d::Zero();  ///< where it occurs
    Eigen::Vector3d pulp_point = Eigen::Vector3d::Zero();
    bool exposed = false;
};

/// Per-vertex maps over the prepared mesh, indexed by vertex handle index (= the index in
/// to_arrays(prepared) when the mesh has no deleted elements).
struct EvaluationMaps {
    /// Distance from each prepared vertex to the original surface, mm: > 0 inside the original
    /// (material removed), ≈ 0 on the untouched root, < 0 where the surface stands outside it.
    std::vector<double> reduction_thickness_mm;
    /// Vertex changed by the preparation (thickness above the unchanged tolerance).
    std::vector<char> changed;
    /// Draft angle asin(n·axis) of the area-weighted vertex normal n: +90° facing occlusally,
    /// 0 parallel to the axis, negative facing away from the insertion direction. 0 where
    /// unchanged.
    std::vector<double> draft_rad;
    /// Undercut against the insertion direction (the crown goes on along −axis): 0 where a ray from
    /// the vertex along +axis escapes the preparation; else the horizontal block-out depth: the
    /// distance outward (along the horizontal part of the normal) to the first point from which
    /// such a ray escapes (capped at 2 mm). 0 on the unchanged root.
    std::vector<double> undercut_mm;
    Summary thickness;               ///< of reduction_thickness_mm over changed vertices
    double undercut_area_mm2 = 0.0;  ///< area (one third of each face per undercut corner)
    double max_undercut_mm = 0.0;
};

enum class AxisSource {
    Given,         ///< EvaluateOptions::axis
    ManualMargin,  ///< from EvaluateOptions::inner_margin (the paper's manual extraction)
    InnerMargin,   ///< from the automatically found inner margin (iterated)
};
const char* to_string(AxisSource source);

/// Everything the evaluator measured.
struct Evaluation {
    Axis axis;  ///< the long axis used (direction occlusal)
    AxisSource axis_source = AxisSource::InnerMargin;
    int axis_iterations = 0;       ///< section passes made to settle the axis
    double axis_change_rad = 0.0;  ///< angle between the last two axis estimates
    Eigen::Vector3d reference_direction = Eigen::Vector3d::UnitX();  ///< angle 0, unit, ⊥ axis
    double unchanged_tolerance_mm = 0.0;  ///< the threshold that separated unchanged from prepared

    // The paper's three parameters (paper sections: 0°, 60°, 120° and their opposite sides).
    ParameterStats occlusal_reduction;  ///< mm: every occlusal sample's depth
    ParameterStats shoulder_width;  ///< mm: six values, sections 0°, 180°, 60°, 240°, 120°, 300°
    ParameterStats convergence;     ///< rad: three values, one per section pair
    // The same around the whole circumference (every circumference step).
    ParameterStats circumference_shoulder_width;  ///< mm, one per section angle
    ParameterStats circumference_convergence;     ///< rad, one per opposite pair
    ParameterStats circumference_wall_angle;      ///< rad, one per section angle

    std::vector<ShoulderSection> sections;  ///< all sections around the axis, by angle
    std::vector<int> paper_sections;  ///< indices into `sections`: 0°, 180°, 60°, 240°, 120°, 300°
    std::vector<int> circumference_sections;  ///< indices into `sections` at the circumference step

    std::vector<Eigen::Vector3d> outer_margin;  ///< border of the untouched root (mesh vertices)
    std::vector<Eigen::Vector3d> inner_margin;  ///< inner turning points of the valid sections
    std::vector<Eigen::Vector3d> occlusal_boundary;  ///< wall-top points of the valid sections
    std::vector<OcclusalSample> occlusal_samples;

    EvaluationMaps maps;
    MarginContinuity continuity;
    VolumeStats volume;
    std::optional<PulpStats> pulp;
    Report report;  ///< non-fatal findings (fallbacks used, sections skipped)
};

}  // namespace crownprep::geo
