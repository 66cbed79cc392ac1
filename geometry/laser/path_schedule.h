#pragma once
// PathSchedule: the job clock of a LaserPath. When each layer and pass starts, where the head is
// at any time, which marks fall in a time window (what the simulator removes when it advances),
// and when each polyline is first and last marked (so a window draws the whole path as one
// buffer and shades what is done by comparing a per-vertex time with the clock).

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "geometry/laser/laser_path.h"

namespace crownprep::geo {

class PathSchedule {
  public:
    PathSchedule() = default;
    /// Precomputes the timing (one scan of every pass). \pre validate_path(*path) passed.
    explicit PathSchedule(std::shared_ptr<const LaserPath> path);

    const LaserPath& path() const { return *path_; }
    const std::shared_ptr<const LaserPath>& shared_path() const { return path_; }
    /// Whole job, s (equals summarize_path(path).time_s).
    double total_s() const { return total_s_; }
    int num_layers() const { return int(layer_start_s_.size()); }
    /// When layer `l` starts marking (after its layer change), s.
    double layer_start_s(int l) const { return layer_start_s_[l]; }
    double layer_end_s(int l) const { return pass_start_s_[l].back(); }
    /// When pass `pass` (1-based) of layer `l` starts; pass = passes + 1 gives the layer's end.
    double pass_start_s(int l, int pass) const { return pass_start_s_[l][pass - 1]; }

    /// When a polyline is first and last worked on (start of its run in its first and last
    /// active pass), and how long one run takes (s).
    struct PolylineTiming {
        double first_start_s = 0.0;
        double last_start_s = 0.0;
        double duration_s = 0.0;
    };
    const PolylineTiming& polyline_timing(int layer, int polyline) const {
        return timing_[layer][polyline];
    }

    /// Where the job is at time t (clamped to [0, total]).
    struct Position {
        int layer = 0;      ///< the layer being marked, or about to start during a layer change
        int pass = 1;       ///< 1-based
        int polyline = -1;  ///< the polyline under the head, -1 in an implicit jump or a change
        bool laser = false;
        bool changing_layer = false;  ///< the robot is moving the focus to `layer`
        bool finished = false;
        Eigen::Vector3d head =
            Eigen::Vector3d::Zero();  ///< the spot's position in the focal plane, mm
        Eigen::Vector3d focus = Eigen::Vector3d::Zero();  ///< the layer's focus
    };
    Position locate(double t_s) const;

    /// A piece of a marked segment, to be applied `weight` times (identical passes are merged).
    struct MarkSpan {
        int layer = 0;
        int polyline = 0;
        int segment = 0;    ///< from points[segment] to points[segment + 1]
        int weight = 1;     ///< number of passes
        double from = 0.0;  ///< fraction of the segment where the piece starts, in [0, 1]
        double to = 1.0;
    };
    /// Visits every mark made in [t0, t1) (s), in execution order within each partial pass and
    /// merged over the complete passes of a layer. Cheap for windows that cover whole passes.
    void visit_marks(double t0_s, double t1_s,
                     const std::function<void(const MarkSpan&)>& visit) const;

  private:
    std::shared_ptr<const LaserPath> path_;
    double total_s_ = 0.0;
    std::vector<double> layer_start_s_;
    std::vector<std::vector<double>> pass_start_s_;  ///< per layer, passes + 1 entries
    std::vector<std::vector<PolylineTiming>> timing_;
};

/// The whole path as line segments for drawing: two vertices per segment, with the times a
/// shader needs to draw what is done, in progress and still to do from one uniform (the clock).
struct PathLineBuffer {
    std::vector<Eigen::Vector3d> vertices;  ///< 2 per segment, mm
    std::vector<float> first_s;  ///< per vertex: the head passes it in the polyline's first pass
    std::vector<float> last_s;   ///< per vertex: ... in its last pass (done after this)
    std::vector<std::uint8_t> laser;  ///< per vertex: 1 marked, 0 jump
    std::vector<std::int32_t> layer;  ///< per vertex
};

/// Flattens `schedule`'s path; jumps only when `include_jumps`.
PathLineBuffer path_line_buffer(const PathSchedule& schedule, bool include_jumps = false);

}  // namespace crownprep::geo
