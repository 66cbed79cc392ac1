#include "geometry/evaluate/margin_outline.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace crownprep::geo {

Eigen::Vector3d reference_direction(const Eigen::Vector3d& a,
                                    const std::optional<Eigen::Vector3d>& preferred) {
    const Eigen::Vector3d candidates[3] = {preferred.value_or(Eigen::Vector3d::UnitX()),
                                           Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()};
    for (const auto& c : candidates) {
        const Eigen::Vector3d p = c - c.dot(a) * a;
        if (c.norm() > 0.0 && p.norm() > 0.2 * c.norm()) return p.normalized();
    }
    return a.unitOrthogonal();
}

MarginOutline::MarginOutline(std::vector<Eigen::Vector3d> loop, const Axis& axis,
                             const Eigen::Vector3d& reference)
    : loop_(std::move(loop)), axis_(axis) {
    e1_ = (reference - reference.dot(axis.direction) * axis.direction).normalized();
    e2_ = axis.direction.cross(e1_);
    xy_.reserve(loop_.size());
    for (const auto& p : loop_) xy_.push_back(project(p));
    arc_.assign(1, 0.0);
    double area2 = 0.0;
    for (std::size_t i = 0; i < xy_.size(); ++i) {
        const auto& p = xy_[i];
        const auto& q = xy_[(i + 1) % xy_.size()];
        arc_.push_back(arc_.back() + (q - p).norm());
        area2 += p.x() * q.y() - p.y() * q.x();
    }
    orientation_ = area2 >= 0.0 ? 1.0 : -1.0;
}

Eigen::Vector2d MarginOutline::project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - axis_.origin;
    return {d.dot(e1_), d.dot(e2_)};
}

Eigen::Vector2d MarginOutline::at_arc(double s) const {
    const double L = perimeter_mm();
    s = std::fmod(s, L);
    if (s < 0.0) s += L;
    const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
    const std::size_t i =
        std::min<std::size_t>(xy_.size() - 1, std::max<std::ptrdiff_t>(1, it - arc_.begin()) - 1);
    const double seg = arc_[i + 1] - arc_[i];
    const double t = seg > 0.0 ? (s - arc_[i]) / seg : 0.0;
    return xy_[i] + t * (xy_[(i + 1) % xy_.size()] - xy_[i]);
}

std::optional<MarginOutline::Hit> MarginOutline::at_angle(double angle, double chord_mm) const {
    if (xy_.size() < 3 || !(perimeter_mm() > 0.0)) return std::nullopt;
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
    double best_t = -1.0, best_s = 0.0;
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < xy_.size(); ++i) {
        const Eigen::Vector2d& p = xy_[i];
        const Eigen::Vector2d e = xy_[(i + 1) % xy_.size()] - p;
        const double den = dir.x() * e.y() - dir.y() * e.x();
        if (std::abs(den) < 1e-15) continue;
        // dir·t = p + e·s  →  t = (p × e) / (dir × e), s = (p × dir) / (dir × e)
        const double t = (p.x() * e.y() - p.y() * e.x()) / den;
        const double s = (p.x() * dir.y() - p.y() * dir.x()) / den;
        if (s < 0.0 || s >= 1.0 || t <= 0.0) continue;
        if (t > best_t) {
            best_t = t;
            best_s = s;
            best_i = i;
        }
    }
    if (best_t <= 0.0) return std::nullopt;
    Hit hit;
    const std::size_t j = (best_i + 1) % loop_.size();
    hit.point = loop_[best_i] + best_s * (loop_[j] - loop_[best_i]);
    hit.arc_mm = arc_[best_i] + best_s * (arc_[best_i + 1] - arc_[best_i]);
    // Tangent: the slope at the hit of a least-squares parabola through the outline within
    // ±chord_mm (in the frame of the chord), which averages out the mesh-edge zigzag like the chord
    // itself but is exact on a circle and follows a changing curvature (a rounded corner meeting a
    // straight side) where the chord's mean direction lags behind it by up to several degrees.
    const double h = std::min(chord_mm, perimeter_mm() / 8.0);
    const Eigen::Vector2d centre = at_arc(hit.arc_mm);
    Eigen::Vector2d tx = at_arc(hit.arc_mm + h) - at_arc(hit.arc_mm - h);
    if (!(tx.norm() > 0.0)) return std::nullopt;
    tx.normalize();
    const Eigen::Vector2d ty(-tx.y(), tx.x());
    constexpr int kSamples = 41;
    Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
    for (int i = 0; i < kSamples; ++i) {
        const double s = -h + 2.0 * h * i / (kSamples - 1);
        const Eigen::Vector2d d = at_arc(hit.arc_mm + s) - centre;
        const double x = d.dot(tx), y = d.dot(ty);
        const Eigen::Vector3d row(1.0, x, x * x);
        AtA += row * row.transpose();
        Atb += row * y;
    }
    const Eigen::Vector3d c = AtA.ldlt().solve(Atb);
    const double slope = c.allFinite() ? c(1) : 0.0;
    const Eigen::Vector2d t = (tx + slope * ty).normalized();
    // Counter-clockwise outline: the outward normal is the tangent turned clockwise.
    const Eigen::Vector2d n = orientation_ * Eigen::Vector2d(t.y(), -t.x());
    hit.outward = (n.x() * e1_ + n.y() * e2_).normalized();
    return hit;
}

double MarginOutline::turn_rad(double arc_mm, double half_window_mm) const {
    if (arc_.empty()) return 0.0;
    const Eigen::Vector2d c = at_arc(arc_mm);
    const Eigen::Vector2d a = c - at_arc(arc_mm - half_window_mm);
    const Eigen::Vector2d b = at_arc(arc_mm + half_window_mm) - c;
    if (!(a.norm() > 0.0) || !(b.norm() > 0.0)) return 0.0;
    return orientation_ * std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
}

}  // namespace crownprep::geo
