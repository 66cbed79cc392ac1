#pragma once
// Internal to geometry/prep: the axis frame the design works in. z runs along the long axis
// (occlusal +), x and y span the plane perpendicular to it; the origin is the axis origin.

#include <Eigen/Core>

#include <cmath>
#include <optional>

namespace crownprep::geo::prep_detail {

struct AxisFrame {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< columns: ex, ey, ez (world)

    /// A right-handed frame with ez = `direction` (unit); ex follows `x_hint` projected on the
    /// plane perpendicular to ez when it is usable, else the world axis least aligned with ez.
    static AxisFrame make(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          const std::optional<Eigen::Vector3d>& x_hint = std::nullopt) {
        AxisFrame f;
        f.origin = origin;
        const Eigen::Vector3d ez = direction.normalized();
        Eigen::Vector3d ex = Eigen::Vector3d::Zero();
        if (x_hint) ex = *x_hint - x_hint->dot(ez) * ez;
        if (!(ex.norm() > 1e-6)) {
            const Eigen::Vector3d a = ez.cwiseAbs();
            const Eigen::Vector3d pick = (a.x() <= a.y() && a.x() <= a.z())
                                             ? Eigen::Vector3d::UnitX()
                                         : (a.y() <= a.z()) ? Eigen::Vector3d::UnitY()
                                                            : Eigen::Vector3d::UnitZ();
            ex = pick - pick.dot(ez) * ez;
        }
        ex.normalize();
        f.R.col(0) = ex;
        f.R.col(1) = ez.cross(ex);
        f.R.col(2) = ez;
        return f;
    }
    Eigen::Vector3d ez() const { return R.col(2); }
    Eigen::Vector3d to_local(const Eigen::Vector3d& p) const {
        return R.transpose() * (p - origin);
    }
    Eigen::Vector3d to_world(const Eigen::Vector3d& q) const { return origin + R * q; }
    Eigen::Vector3d dir_to_world(const Eigen::Vector3d& d) const { return R * d; }
};

/// z of the 2D cross product (b - a) × (c - a): twice the signed area of (a, b, c), > 0 counter-
/// clockwise.
inline double orient2d(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c) {
    return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
}

/// Polar angle in [0, 2π).
inline double polar_angle(const Eigen::Vector2d& p) {
    const double a = std::atan2(p.y(), p.x());
    return a < 0 ? a + 2.0 * 3.14159265358979323846 : a;
}

}  // namespace crownprep::geo::prep_detail
