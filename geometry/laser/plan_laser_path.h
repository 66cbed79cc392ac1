#pragma once
// Laser path planning (stage 11): from the original tooth, the prepared tooth (the design) and
// the long axis to the layers, passes, contours and hatches of the robot's job.
//
// Layer geometry. One beam direction per job, within a cone about the long axis (default the
// axis itself, pointing apically from the occlusal side); every layer is a focal plane
// perpendicular to it, 0.1 mm apart, peeling the removal volume (inside the original, outside
// the design) from the occlusal side down. The axial walls of a preparation converge towards
// the occlusal side, so every point the design removes is visible along the axis, above the
// remaining tooth: planes also serve the walls, which come out as terraces 0.1 mm tall and
// layer·tan(half convergence) wide (5 um at 6°), far below the robot's 50-170 um. Conical
// shells would avoid the terraces but need a focus that moves within a layer. Where the design
// has an undercut along the axis, the planner tilts the beam within the cone to the direction
// that reaches most (reported: path.unreachable_mm3, a warning when > 0).
//
// Reach check. The tooth is modelled as columns along the beam (pitch grid_mm): in each column
// the design's first surface seen from the source is the floor; material above it is removed,
// material below it that the design does not keep cannot be reached without cutting through the
// design (unreachable). The beam thus never passes through tooth that stays.
//
// Depth control. The ablation follows the surface (the Rayleigh range, 1.07 mm, is ten layers),
// so depth is set by counting passes: a pass removes 4.2 um of enamel or 8.6 um of dentine
// (tissue_ablation.h). In each layer every column gets the number of passes that brings it to
// max(floor, layer bottom), and the planner keeps a model of the surface (the same track model
// the simulator uses, at the planner's pitch) so a column that got too little or too much in one
// layer is corrected in the next. Passes of a layer differ only in which polylines they mark: a
// polyline carries its pass range. A column with no design below it (a bulge's overhang beyond
// the margin) is modelled as enamel throughout: deeper cuts there harm nothing, while enamel and
// dentine alternating at column scale (a CBCT enamel surface running along the beam) would leave
// skins of up to half their height (0.45 mm on the sample); it costs ~4 % of the job there.
//
// Within a layer: (1) contours: the layer's boundary against finished design surfaces (walls,
// the occlusal floor), offset by the groove radius R (27 um) so the beam's flank never touches
// the design; marked in every pass the neighbouring columns need, first in each pass; (2) hatch:
// straight lines at spacing spot·(1 - overlap), rotated by hatch_rotation_rad each layer, cut
// into pieces of equal pass count (what the contour already removed is deducted), ordered as a
// serpentine (each next stroke on the adjacent line, from its nearer end) with the laser off on
// the jumps. Hatch never runs closer than R to a finished design surface nor beyond the
// material; between hatch lines and the contour there is never more than one line spacing.
//
// Time estimate: marking length / scan speed + jumps (length / jump_speed_mm_s +
// jump_delay_s each) + layer changes (layer_change_s each); see LaserParameters for the
// assumed jump and layer-change figures.
// For the sample molar with default parameters it is ~35 min (30 marking, 5 jumps, 0.5 layer
// changes) against the published ~17 min per molar (Yuan et al. 2016): the 300 uJ pulses in a
// 38 um spot give 53 J/cm², ~7x the optimum fluence of the material constants, where the log
// law yields ~55 % of the optimum's mm³/J (at the optimum the marking would take ~16 min, the
// job ~21); the jump delays are assumed, and the published removal volume is not known.

#include <Eigen/Core>

#include <memory>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/laser/laser_path.h"

namespace crownprep::geo {

class AblationSimulator;

struct LaserPlanOptions {
    MaterialModel material;
    /// Column pitch of the planner's tooth model (mm); 0: the default line spacing (19 um).
    double grid_mm = 0.0;
    /// Beam directions considered, as a half-angle about the long axis (rad; 20°).
    double cone_half_angle_rad = 0.3490658503988659;
    /// Tilt the beam within the cone when the axis direction leaves material unreachable.
    bool search_direction = true;
    /// Worker threads (0: all cores).
    int threads = 0;
    /// Guard at the enamel-dentine junction (0: off): where a column within this many columns is
    /// dentine at the same height, an enamel column's passes are counted as dentine's. A groove
    /// cannot give neighbouring columns 4 and 9 um a pass, so what the enamel needs runs the
    /// dentine side ahead; guarded, the dentine is never cut deeper than a pass beyond the design
    /// and the enamel there lags instead (residual for a finishing job). Measured with 2 columns
    /// on `crownprep run`'s sample (seed 1): with the CBCT's enamel over-ablation max 0.23 ->
    /// 0.008 mm, but residual max 0.30 -> 0.52 mm and residual beyond a layer on 36 % of the
    /// floors (1.4 % unguarded); with the fixed 1.5 mm shell over max 0.100 -> 0.016 mm, residual
    /// max 0.156 -> 0.166 mm, beyond a layer on 3.1 % of the floors (0.7 %). Off by default: it
    /// trades the one error for the other.
    int junction_guard_cells = 0;
};

/// Finishing jobs after the main one (append_finishing_jobs).
struct FinishingOptions {
    int rounds = 0;                ///< finishing jobs after the main one, 0-8 (0: none)
    int junction_guard_cells = 1;  ///< the finishing planner's junction guard (LaserPlanOptions)
    double scan_voxel_mm = 0.02;   ///< the scan's pitch across the beam: the simulator's dexels
    int threads = 0;               ///< 0: all cores
};

/// Precompute / solve: create() models the tooth as columns along the chosen beam direction
/// (the expensive part: casting the original, the design and the enamel); plan() lays out the
/// layers for given laser parameters (the slider part: spot, overlap, speed, rate, layer step).
class LaserPlanner {
  public:
    /// \param original  closed mesh of the tooth before preparation (mm).
    /// \param prepared  closed mesh of the design, inside `original` where the tooth stays.
    /// \param axis      long axis; direction points occlusally (the beam comes from that side).
    /// \param enamel    optional closed mesh whose inside is enamel; else the material model's
    ///                  fixed enamel thickness from the original's surface.
    /// Errors: InvalidInput (empty or non-finite mesh, zero axis, bad options, nothing to
    /// remove, a tooth too large for the grid), Cancelled.
    [[nodiscard]] static Result<LaserPlanner> create(const TriMesh& original,
                                                     const TriMesh& prepared, const Axis& axis,
                                                     const LaserPlanOptions& options = {},
                                                     const TriMesh* enamel = nullptr,
                                                     Report* report = nullptr,
                                                     const Progress& progress = {});

    /// A finishing job: the removal left after (part of) a job, measured as the simulator
    /// holds it (its dexels and their tissues, as a scan along the beam would give them), down
    /// to `prepared`. The planner works on the simulator's own columns and frame, so its model
    /// of what is left is the measurement itself, not a mesh cast again on another lattice
    /// (which puts a steep wall half a column off and reads as material on it). The beam is the
    /// simulator's: the finishing layers append to the job as one path. Marks beyond the
    /// material stay within half a spot of what is there now (the state's surface).
    /// Errors: InvalidInput (empty or non-finite design, bad options), Cancelled.
    [[nodiscard]] static Result<LaserPlanner> create_finishing(const AblationSimulator& state,
                                                               const TriMesh& prepared,
                                                               const Axis& axis,
                                                               const LaserPlanOptions& options = {},
                                                               const Progress& progress = {});

    /// Plans the job. Errors: InvalidInput (invalid parameters, fluence below an ablation
    /// threshold, line spacing below half the planner's pitch: the message gives the largest
    /// overlap the spot allows; finer lines need a planner created with grid_mm <= 2 x the
    /// spacing), Cancelled.
    [[nodiscard]] Result<LaserPath> plan(const LaserParameters& laser, Report* report = nullptr,
                                         const Progress& progress = {}) const;

    /// Unit beam direction (towards the tooth).
    Eigen::Vector3d beam_direction() const;
    /// Angle between the beam and -axis (rad).
    double tilt_rad() const;
    double removal_volume_mm3() const;
    double unreachable_mm3() const;
    /// What the beam along the axis could not reach (before any tilt).
    double axis_unreachable_mm3() const;
    double grid_mm() const;

    LaserPlanner(LaserPlanner&&) noexcept;
    LaserPlanner& operator=(LaserPlanner&&) noexcept;
    ~LaserPlanner();

  private:
    struct Impl;
    LaserPlanner();
    std::unique_ptr<Impl> impl_;
};

/// Scan and finish: each round simulates the job so far on `original` (an ideal robot, what a
/// scan along the beam then measures), plans a finishing job from that result down to
/// `prepared` (LaserPlanner::create_finishing, with finishing.junction_guard_cells) and appends
/// its layers to `job`, which stays one path along one beam. A main job planned with the
/// junction guard leaves enamel where the junction runs along the beam instead of pitting the
/// design; the rounds take that off from what is really there. Stops early when a round finds
/// nothing to mark. `enamel` and `options.material` as for the main job (the simulator's tissue
/// model). Returns the rounds that added layers; `job.totals` are summed again.
/// Errors: InvalidInput (rounds outside [0, 8], those of AblationSimulator::create and
/// LaserPlanner::create_finishing), Cancelled.
[[nodiscard]] Result<int> append_finishing_jobs(LaserPath& job, const TriMesh& original,
                                                const TriMesh& prepared, const Axis& axis,
                                                const LaserPlanOptions& options,
                                                const FinishingOptions& finishing,
                                                const TriMesh* enamel = nullptr,
                                                const Progress& progress = {});

/// One-off: LaserPlanner::create + plan. Errors: as those.
[[nodiscard]] Result<LaserPath> plan_laser_path(const TriMesh& original, const TriMesh& prepared,
                                                const Axis& axis, const LaserParameters& laser = {},
                                                const LaserPlanOptions& options = {},
                                                const TriMesh* enamel = nullptr,
                                                Report* report = nullptr,
                                                const Progress& progress = {});

}  // namespace crownprep::geo
