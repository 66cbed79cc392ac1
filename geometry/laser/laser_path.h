#pragma once
// LaserPath: what the robot and its scanner do, layer by layer, and what it costs in time.
//
// Execution model (the one the time estimate, the schedule, the simulator and PATH.json share):
// the layers run in order; between two layers the robot moves the focus (layer_change_s). A
// layer runs `passes` passes over the same focal plane; pass k visits, in list order, the layer's
// polylines whose pass range [first_pass, last_pass] contains k. Laser-on polylines are marked
// at mark_speed_mm_s; laser-off polylines are jumps at jump_speed_mm_s plus jump_delay_s each.
// A pass range may have a stride: the planner interlaces its hatch, odd passes on one set of
// lines and even passes on a set shifted by half the line spacing (which cancels the ripple a
// single set of Gaussian tracks leaves), so a hatch piece typically runs in passes 1, 3, 5, ...
// When a polyline does not start where the previous active one ended, the head jumps there
// (timed like an explicit jump). So a hatch line that needs 24 passes in the middle of a layer
// and 3 near the preparation's occlusal floor is stored once per distinct count, not 24 times.

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/laser/laser_parameters.h"
#include "geometry/laser/tissue_ablation.h"

namespace crownprep::geo {

/// One polyline of a layer, marked (laser on) or jumped (laser off) in passes first_pass,
/// first_pass + pass_step, ... up to last_pass.
struct PathPolyline {
    bool laser = true;
    bool contour = false;  ///< a contour along the layer's boundary (else hatch or jump)
    int first_pass = 1;    ///< 1-based, inclusive
    int last_pass = 1;     ///< inclusive, >= first_pass
    int pass_step = 1;     ///< >= 1
    std::vector<Eigen::Vector3d> points;  ///< #P by 3, mm, scan frame, in the layer's focal plane

    bool active(int pass) const {
        return pass >= first_pass && pass <= last_pass && (pass - first_pass) % pass_step == 0;
    }
    int pass_count() const { return (last_pass - first_pass) / pass_step + 1; }
    /// How many of the passes [k0, k1] it runs in.
    int passes_within(int k0, int k1) const {
        int lo = std::max(first_pass, k0);
        lo = first_pass + ((lo - first_pass + pass_step - 1) / pass_step) * pass_step;
        const int hi = std::min(last_pass, k1);
        return hi >= lo ? (hi - lo) / pass_step + 1 : 0;
    }
    double length_mm() const;
};

/// One focal plane: the robot holds the focus, the scanner runs `passes` passes.
struct PathLayer {
    int index = 0;
    Eigen::Vector3d focus =
        Eigen::Vector3d::Zero();  ///< a point of the focal plane on the beam axis, mm
    Eigen::Vector3d direction =
        -Eigen::Vector3d::UnitZ();  ///< unit, the beam's travel (into the tooth)
    int passes = 1;
    double hatch_angle_rad = 0.0;  ///< of the hatch lines in the focal plane (informational)
    double mark_speed_mm_s = 1900.0;
    double jump_speed_mm_s = 5000.0;
    std::vector<PathPolyline> polylines;
};

/// Sums over a path under the execution model above.
struct PathTotals {
    double time_s = 0.0;  ///< marking + jumps + layer changes
    double marking_time_s = 0.0;
    double jump_time_s = 0.0;  ///< travel + delays
    double layer_change_time_s = 0.0;
    double length_mm = 0.0;  ///< marked length, every pass counted
    double jump_length_mm = 0.0;
    std::uint64_t jumps = 0;
    std::uint64_t passes = 0;  ///< over all layers
    std::uint64_t pulses = 0;  ///< marking time × repetition rate
};

/// A planned job.
struct LaserPath {
    LaserParameters laser;
    MaterialModel material;
    Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  ///< unit beam direction of the job
    std::vector<PathLayer> layers;
    double volume_mm3 = 0.0;  ///< material to remove: inside the original, outside the design
    double unreachable_mm3 =
        0.0;  ///< of it, what the beam cannot reach without crossing the design
    /// What the planner's own model of the removal leaves (walls kept clear of the beam's flank,
    /// rounding to whole passes); the simulator measures it independently.
    double predicted_residual_mm3 = 0.0;
    /// The first layer of each finishing job (append_finishing_jobs), ascending: the robot stops
    /// there to scan, and at the chair plans that job from its scan (these layers predict it).
    /// Empty: one job.
    std::vector<int> finishing_starts;
    PathTotals totals;  ///< summarize_path(*this), filled by the planner and the JSON reader
};

/// How far a path's point may lie from its layer's focus (mm): a scanner's field is centimetres.
inline constexpr double kMaxPointOffsetMm = 1000.0;

/// Structural checks: parameters valid, every layer's direction unit and equal to the path's
/// (one beam direction per job), passes >= 1, pass ranges inside [1, passes], points finite and
/// within kMaxPointOffsetMm of the layer's focus, each polyline >= 2 points (laser on) or >= 1,
/// speeds > 0.
/// Errors: InvalidInput naming the layer, polyline and point.
[[nodiscard]] Result<void> validate_path(const LaserPath& path);

/// Times and lengths under the execution model. \pre validate_path passed.
PathTotals summarize_path(const LaserPath& path);

/// One straight move of the head in a pass (for timing, drawing and simulation).
struct PathMove {
    int polyline = -1;  ///< index in the layer, or -1 for an implicit jump between polylines
    int segment = 0;    ///< index of the segment within the polyline
    bool laser = false;
    bool delay = false;  ///< a jump's settling time: from == to, duration = jump_delay_s
    Eigen::Vector3d from, to;
    double duration_s = 0.0;  ///< travel time (a jump's delay is a separate move of zero length)
};

/// Where the head is after pass `pass` of `layer`: the last point of the last polyline active in
/// it, or in an earlier pass when none is; false before the layer's first mark (pass 0).
bool head_after_pass(const PathLayer& layer, int pass, Eigen::Vector3d& head);

/// Calls `visit` for every move of pass `pass` of `layer`, in execution order, starting from
/// `head` (the head's position before the pass; nullptr: at the first point). Jump delays come
/// as moves with from == to and the delay as duration. Returns the head's final position.
template <class Visit>
Eigen::Vector3d for_each_move(const PathLayer& layer, int pass, const Eigen::Vector3d* head,
                              double jump_delay_s, Visit&& visit);

// ---- implementation of the template ----
template <class Visit>
Eigen::Vector3d for_each_move(const PathLayer& layer, int pass, const Eigen::Vector3d* head,
                              double jump_delay_s, Visit&& visit) {
    bool have = head != nullptr;
    Eigen::Vector3d at = have ? *head : Eigen::Vector3d::Zero();
    for (int i = 0; i < int(layer.polylines.size()); ++i) {
        const PathPolyline& pl = layer.polylines[i];
        if (!pl.active(pass) || pl.points.empty()) continue;
        if (have && (pl.points.front() - at).squaredNorm() > 1e-18) {
            PathMove j;
            j.from = at;
            j.to = pl.points.front();
            j.duration_s = (j.to - j.from).norm() / layer.jump_speed_mm_s;
            visit(j);
            PathMove d;
            d.delay = true;
            d.from = d.to = j.to;
            d.duration_s = jump_delay_s;
            visit(d);
        }
        at = pl.points.front();
        have = true;
        const double speed = pl.laser ? layer.mark_speed_mm_s : layer.jump_speed_mm_s;
        for (std::size_t s = 0; s + 1 < pl.points.size(); ++s) {
            PathMove m;
            m.polyline = i;
            m.segment = int(s);
            m.laser = pl.laser;
            m.from = pl.points[s];
            m.to = pl.points[s + 1];
            m.duration_s = (m.to - m.from).norm() / speed;
            visit(m);
        }
        if (!pl.laser) {
            PathMove d;
            d.delay = true;
            d.polyline = i;
            d.segment = int(pl.points.size()) - 1;
            d.from = d.to = pl.points.back();
            d.duration_s = jump_delay_s;
            visit(d);
        }
        at = pl.points.back();
    }
    return at;
}

}  // namespace crownprep::geo
