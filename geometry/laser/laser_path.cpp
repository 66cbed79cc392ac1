#include "geometry/laser/laser_path.h"

#include <cmath>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "geometry/laser/detail/parallel.h"

namespace crownprep::geo {

double PathPolyline::length_mm() const {
    double len = 0.0;
    for (std::size_t i = 1; i < points.size(); ++i) len += (points[i] - points[i - 1]).norm();
    return len;
}

bool head_after_pass(const PathLayer& layer, int pass, Eigen::Vector3d& head) {
    for (int k = pass; k >= 1; --k)
        for (auto it = layer.polylines.rbegin(); it != layer.polylines.rend(); ++it)
            if (it->active(k) && !it->points.empty()) {
                head = it->points.back();
                return true;
            }
    return false;
}

Result<void> validate_path(const LaserPath& path) {
    if (auto ok = validate(path.laser); !ok) return ok;
    if (auto ok = validate(path.material); !ok) return ok;
    const auto fail = [](const std::string& what) {
        return Error{ErrorCode::InvalidInput, "laser path: " + what};
    };
    if (!path.direction.allFinite() || std::abs(path.direction.norm() - 1.0) > 1e-6)
        return fail("the beam direction is not a unit vector");
    if (!std::isfinite(path.volume_mm3) || !std::isfinite(path.unreachable_mm3) ||
        !std::isfinite(path.predicted_residual_mm3))
        return fail("a volume is not finite");
    for (std::size_t k = 0; k < path.finishing_starts.size(); ++k) {
        const int start = path.finishing_starts[k];
        const int after = k ? path.finishing_starts[k - 1] : 0;
        if (start <= after || start >= int(path.layers.size()))
            return fail("finishing job " + std::to_string(k + 1) + " starts at layer " +
                        std::to_string(start) + ": not after " + std::to_string(after) +
                        " and before the last layer (" + std::to_string(path.layers.size()) +
                        " layers)");
    }
    for (std::size_t l = 0; l < path.layers.size(); ++l) {
        const PathLayer& layer = path.layers[l];
        const std::string where = "layer " + std::to_string(l);
        if (!layer.focus.allFinite()) return fail(where + ": focus is not finite");
        if (!layer.direction.allFinite() || (layer.direction - path.direction).norm() > 1e-6)
            return fail(where +
                        ": its beam direction differs from the path's (one direction per job)");
        if (layer.passes < 1 || layer.passes > 100000)
            return fail(where + ": passes = " + std::to_string(layer.passes) +
                        " is outside [1, 100000]");
        if (!(layer.mark_speed_mm_s > 0) || !(layer.jump_speed_mm_s > 0) ||
            !std::isfinite(layer.mark_speed_mm_s) || !std::isfinite(layer.jump_speed_mm_s))
            return fail(where + ": speeds must be finite and > 0");
        for (std::size_t i = 0; i < layer.polylines.size(); ++i) {
            const PathPolyline& pl = layer.polylines[i];
            // The place, spelled out only for an error (a molar's job has a million polylines).
            const auto at = [&] { return where + ", polyline " + std::to_string(i); };
            if (pl.pass_step < 1 || pl.pass_step > layer.passes)
                return fail(at() + ": pass step " + std::to_string(pl.pass_step) +
                            " is outside [1, passes]");
            if (pl.first_pass < 1 || pl.last_pass < pl.first_pass || pl.last_pass > layer.passes)
                return fail(at() + ": pass range [" + std::to_string(pl.first_pass) + ", " +
                            std::to_string(pl.last_pass) + "] is not inside [1, " +
                            std::to_string(layer.passes) + "]");
            if (pl.points.size() < (pl.laser ? 2u : 1u))
                return fail(at() + ": has " + std::to_string(pl.points.size()) +
                            " point(s); a marked polyline needs 2");
            for (std::size_t p = 0; p < pl.points.size(); ++p) {
                if (!pl.points[p].allFinite())
                    return fail(at() + ", point " + std::to_string(p) + ": not finite");
                // A scanner's field is centimetres across: a point a metre off the layer's
                // focus is a broken file, and would make every time and grid downstream
                // overflow (the simulator sized its grid from it).
                const double off = (pl.points[p] - layer.focus).norm();
                if (!(off <= kMaxPointOffsetMm)) {
                    std::ostringstream msg;
                    const Eigen::Vector3d& q = pl.points[p];
                    msg << at() << ", point " << p << " (" << q.x() << ", " << q.y() << ", "
                        << q.z() << ") lies more than " << kMaxPointOffsetMm
                        << " mm from the layer's focus: not a dental job";
                    return fail(msg.str());
                }
            }
        }
    }
    return {};
}

PathTotals summarize_path(const LaserPath& path) {
    // Layers are independent (each pass's moves depend on its layer only): summed per layer in
    // parallel, then in layer order (deterministic). Worker w takes layers w, w + t, ...: the
    // occlusal layers, with the most passes, are not all one worker's.
    const double delay = path.laser.jump_delay_s;
    std::vector<PathTotals> per(path.layers.size());
    const unsigned hw = std::thread::hardware_concurrency();
    const std::size_t workers =
        std::max<std::size_t>(1, std::min<std::size_t>(hw ? hw : 1, path.layers.size()));
    laser_detail::parallel_chunks_indexed(
        workers, int(workers), [&](std::size_t, std::size_t, std::size_t w) {
            for (std::size_t l = w; l < path.layers.size(); l += workers) {
                const PathLayer& layer = path.layers[l];
                PathTotals& t = per[l];
                // The first pass of a layer starts where the robot put the head: no jump
                // before it.
                for (int k = 1; k <= layer.passes; ++k) {
                    ++t.passes;
                    Eigen::Vector3d head = Eigen::Vector3d::Zero();
                    const bool have = head_after_pass(layer, k - 1, head);
                    for_each_move(layer, k, have ? &head : nullptr, delay, [&](const PathMove& m) {
                        const double len = (m.to - m.from).norm();
                        if (m.laser) {
                            t.length_mm += len;
                            t.marking_time_s += m.duration_s;
                        } else {
                            t.jump_length_mm += len;
                            t.jump_time_s += m.duration_s;
                            if (m.delay) ++t.jumps;
                        }
                    });
                }
            }
        });
    PathTotals t;
    for (std::size_t l = 0; l < per.size(); ++l) {
        if (l > 0) t.layer_change_time_s += path.laser.layer_change_s;
        t.passes += per[l].passes;
        t.length_mm += per[l].length_mm;
        t.marking_time_s += per[l].marking_time_s;
        t.jump_length_mm += per[l].jump_length_mm;
        t.jump_time_s += per[l].jump_time_s;
        t.jumps += per[l].jumps;
    }
    t.time_s = t.marking_time_s + t.jump_time_s + t.layer_change_time_s;
    t.pulses =
        std::uint64_t(std::llround(t.marking_time_s * path.laser.repetition_rate_khz * 1000.0));
    return t;
}

}  // namespace crownprep::geo
