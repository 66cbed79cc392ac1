#pragma once
// MarginOutline: a margin loop seen along the long axis (projected onto the plane perpendicular
// to it), for placing the cross-sections: where a direction about the axis meets the outline, and
// the outline's outward normal there.

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "geometry/axis/long_axis.h"

namespace crownprep::geo {

class MarginOutline {
  public:
    /// `loop`: the closed margin (#P ≥ 3, mm, either orientation). `reference`: the direction of
    /// angle 0 (projected onto the plane ⊥ axis; must not be parallel to the axis).
    MarginOutline(std::vector<Eigen::Vector3d> loop, const Axis& axis,
                  const Eigen::Vector3d& reference);

    struct Hit {
        Eigen::Vector3d point = Eigen::Vector3d::Zero();     ///< on the 3D loop, mm
        Eigen::Vector3d outward = Eigen::Vector3d::UnitX();  ///< outline normal, unit, ⊥ axis
        double arc_mm = 0.0;  ///< arc position on the projected outline
    };

    /// Where the ray from the axis in direction `angle_rad` (counter-clockwise about the axis from
    /// the reference) leaves the outline (the outermost crossing), with the outline normal from the
    /// chord between the outline points `chord_mm` before and after it (which averages out the
    /// mesh-edge zigzag of a margin made of mesh vertices). nullopt when the ray misses.
    std::optional<Hit> at_angle(double angle_rad, double chord_mm = 0.75) const;

    /// How much the outline turns (rad) between the chords of `half_window_mm` before and after
    /// arc position `arc_mm`: > 0 where it is convex, < 0 where concave; ~0 on a straight part.
    /// At a sharp corner "the normal of the outline", and a width measured along it, are
    /// ill-defined (an inward offset of a concave corner has a corner of its own).
    double turn_rad(double arc_mm, double half_window_mm) const;

    /// 2D coordinates of a point in the axis frame (e1 = reference, e2 = axis × e1), mm.
    Eigen::Vector2d project(const Eigen::Vector3d& p) const;
    const Eigen::Vector3d& e1() const { return e1_; }
    const Eigen::Vector3d& e2() const { return e2_; }
    double perimeter_mm() const { return arc_.empty() ? 0.0 : arc_.back(); }

  private:
    Eigen::Vector2d at_arc(double s) const;

    std::vector<Eigen::Vector3d> loop_;
    std::vector<Eigen::Vector2d> xy_;
    std::vector<double> arc_;  ///< cumulative, #P + 1 (closing segment included)
    Axis axis_;
    Eigen::Vector3d e1_, e2_;
    double orientation_ = 1.0;  ///< +1 counter-clockwise in (e1, e2)
};

/// The reference direction for angle 0: `preferred` projected onto the plane ⊥ `axis_direction`,
/// or world +x (then +z) when it is absent or nearly parallel to the axis. Unit.
Eigen::Vector3d reference_direction(const Eigen::Vector3d& axis_direction,
                                    const std::optional<Eigen::Vector3d>& preferred = std::nullopt);

}  // namespace crownprep::geo
