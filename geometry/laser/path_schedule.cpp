#include "geometry/laser/path_schedule.h"

#include <algorithm>
#include <utility>

namespace crownprep::geo {

PathSchedule::PathSchedule(std::shared_ptr<const LaserPath> path) : path_(std::move(path)) {
    const LaserPath& p = *path_;
    const double delay = p.laser.jump_delay_s;
    double t = 0.0;
    const std::size_t n = p.layers.size();
    layer_start_s_.resize(n);
    pass_start_s_.resize(n);
    timing_.resize(n);
    for (std::size_t l = 0; l < n; ++l) {
        const PathLayer& layer = p.layers[l];
        if (l > 0) t += p.laser.layer_change_s;
        layer_start_s_[l] = t;
        pass_start_s_[l].resize(std::size_t(layer.passes) + 1);
        std::vector<PolylineTiming>& timing = timing_[l];
        timing.assign(layer.polylines.size(), PolylineTiming{});
        std::vector<char> seen(layer.polylines.size(), 0);
        for (std::size_t i = 0; i < layer.polylines.size(); ++i) {
            const PathPolyline& pl = layer.polylines[i];
            timing[i].duration_s =
                pl.length_mm() / (pl.laser ? layer.mark_speed_mm_s : layer.jump_speed_mm_s) +
                (pl.laser ? 0.0 : delay);
        }
        for (int k = 1; k <= layer.passes; ++k) {
            pass_start_s_[l][std::size_t(k) - 1] = t;
            Eigen::Vector3d head = Eigen::Vector3d::Zero();
            const bool have = head_after_pass(layer, k - 1, head);
            for_each_move(layer, k, have ? &head : nullptr, delay, [&](const PathMove& m) {
                if (m.polyline >= 0 && m.segment == 0 && !m.delay) {
                    PolylineTiming& pt = timing[std::size_t(m.polyline)];
                    if (!seen[std::size_t(m.polyline)]) {
                        pt.first_start_s = t;
                        seen[std::size_t(m.polyline)] = 1;
                    }
                    pt.last_start_s = t;
                }
                t += m.duration_s;
            });
        }
        pass_start_s_[l][std::size_t(layer.passes)] = t;
    }
    total_s_ = t;
}

PathSchedule::Position PathSchedule::locate(double t) const {
    Position pos;
    if (!path_ || path_->layers.empty()) {
        pos.finished = true;
        return pos;
    }
    const LaserPath& p = *path_;
    t = std::clamp(t, 0.0, total_s_);
    int l = int(std::upper_bound(layer_start_s_.begin(), layer_start_s_.end(), t) -
                layer_start_s_.begin()) -
            1;
    l = std::max(l, 0);
    const int n = num_layers();
    const auto first_point = [&](int layer) {
        for (const PathPolyline& pl : p.layers[std::size_t(layer)].polylines)
            if (!pl.points.empty()) return pl.points.front();
        return p.layers[std::size_t(layer)].focus;
    };
    if (t >= layer_end_s(l)) {
        if (l + 1 < n) {
            pos.layer = l + 1;
            pos.changing_layer = true;
            pos.focus = p.layers[std::size_t(l + 1)].focus;
            pos.head = first_point(l + 1);
            return pos;
        }
        pos.layer = l;
        pos.pass = p.layers[std::size_t(l)].passes;
        pos.finished = true;
        pos.focus = p.layers[std::size_t(l)].focus;
        pos.head = first_point(l);
        return pos;
    }
    const PathLayer& layer = p.layers[std::size_t(l)];
    const auto& ps = pass_start_s_[std::size_t(l)];
    int k = int(std::upper_bound(ps.begin(), ps.end(), t) - ps.begin());
    k = std::clamp(k, 1, layer.passes);
    pos.layer = l;
    pos.pass = k;
    pos.focus = layer.focus;
    pos.head = first_point(l);
    double clock = ps[std::size_t(k) - 1];
    bool found = false;
    Eigen::Vector3d head = Eigen::Vector3d::Zero();
    const bool have = head_after_pass(layer, k - 1, head);
    for_each_move(layer, k, have ? &head : nullptr, p.laser.jump_delay_s, [&](const PathMove& m) {
        if (found) return;
        if (t < clock + m.duration_s) {
            const double f = m.duration_s > 0 ? (t - clock) / m.duration_s : 0.0;
            pos.head = m.from + f * (m.to - m.from);
            pos.laser = m.laser;
            pos.polyline = m.polyline;
            found = true;
            return;
        }
        clock += m.duration_s;
        pos.head = m.to;
    });
    return pos;
}

void PathSchedule::visit_marks(double t0, double t1,
                               const std::function<void(const MarkSpan&)>& visit) const {
    if (!path_ || !(t1 > t0)) return;
    const LaserPath& p = *path_;
    const int n = num_layers();
    for (int l = 0; l < n; ++l) {
        if (layer_end_s(l) <= t0) continue;
        if (layer_start_s(l) >= t1) break;
        const PathLayer& layer = p.layers[std::size_t(l)];
        const auto& ps = pass_start_s_[std::size_t(l)];
        // Complete passes [k0, k1] are merged; the partial ones are walked move by move.
        int k0 = layer.passes + 1, k1 = 0;
        for (int k = 1; k <= layer.passes; ++k)
            if (ps[std::size_t(k) - 1] >= t0 && ps[std::size_t(k)] <= t1) {
                k0 = std::min(k0, k);
                k1 = std::max(k1, k);
            }
        if (k1 >= k0) {
            for (int i = 0; i < int(layer.polylines.size()); ++i) {
                const PathPolyline& pl = layer.polylines[std::size_t(i)];
                if (!pl.laser) continue;
                const int w = pl.passes_within(k0, k1);
                if (w <= 0) continue;
                for (int s = 0; s + 1 < int(pl.points.size()); ++s)
                    visit(MarkSpan{l, i, s, w, 0.0, 1.0});
            }
        }
        for (int k = 1; k <= layer.passes; ++k) {
            const double a = ps[std::size_t(k) - 1], b = ps[std::size_t(k)];
            const bool complete = a >= t0 && b <= t1;
            const bool overlaps = b > t0 && a < t1;
            if (complete || !overlaps) continue;
            Eigen::Vector3d head = Eigen::Vector3d::Zero();
            const bool have = head_after_pass(layer, k - 1, head);
            double clock = a;
            for_each_move(layer, k, have ? &head : nullptr, p.laser.jump_delay_s,
                          [&](const PathMove& m) {
                              const double m0 = clock, m1 = clock + m.duration_s;
                              clock = m1;
                              if (!m.laser || !(m.duration_s > 0)) return;
                              const double lo = std::max(m0, t0), hi = std::min(m1, t1);
                              if (!(hi > lo)) return;
                              visit(MarkSpan{l, m.polyline, m.segment, 1, (lo - m0) / m.duration_s,
                                             (hi - m0) / m.duration_s});
                          });
        }
    }
}

PathLineBuffer path_line_buffer(const PathSchedule& schedule, bool include_jumps) {
    PathLineBuffer out;
    const LaserPath& p = schedule.path();
    for (int l = 0; l < int(p.layers.size()); ++l) {
        const PathLayer& layer = p.layers[std::size_t(l)];
        for (int i = 0; i < int(layer.polylines.size()); ++i) {
            const PathPolyline& pl = layer.polylines[std::size_t(i)];
            if (!pl.laser && !include_jumps) continue;
            const auto& tm = schedule.polyline_timing(l, i);
            const double speed = pl.laser ? layer.mark_speed_mm_s : layer.jump_speed_mm_s;
            double along = 0.0;
            for (std::size_t s = 0; s + 1 < pl.points.size(); ++s) {
                const double len = (pl.points[s + 1] - pl.points[s]).norm();
                for (int e = 0; e < 2; ++e) {
                    const double at = (along + (e ? len : 0.0)) / speed;
                    out.vertices.push_back(pl.points[s + std::size_t(e)]);
                    out.first_s.push_back(float(tm.first_start_s + at));
                    out.last_s.push_back(float(tm.last_start_s + at));
                    out.laser.push_back(pl.laser ? 1 : 0);
                    out.layer.push_back(l);
                }
                along += len;
            }
        }
    }
    return out;
}

}  // namespace crownprep::geo
