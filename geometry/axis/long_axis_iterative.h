#pragma once
// A long axis that does not depend on where the user clicks (issue 9). The paper stratifies the
// tooth by the geodesic distance from ONE origin on the crown and fits a line through the layer
// centres: the layers are rings about the line through the origin, so an origin on a cusp tip
// tilts the axis towards that cusp (10-13 degrees on the sample). Here the origin moves to the
// centre of the crown and the fit leaves out the root tips:
//   1. fit the paper's line from the current origin (the first time, from the click: all layers,
//      as the paper does), after that through the centres of the layers in the occlusal
//      `fit_fraction` of the geodesic range (crown, trunk and the cervical part of the roots; the
//      apical part, where molar roots curve distally, tilts the line by ~1 degree);
//   2. cut the tooth across that line at its widest (the crown at its height of contour) and take
//      the centroid of that cross-section: the crown's centre, which a tilted first line barely
//      moves;
//   3. the new origin is where the line through that centre, along the fitted direction, leaves
//      the crown occlusally; repeat until origin and direction settle.
// Measured on the sample (seeds 1-10, cusp tips, the fossa, a point 1 mm off a tip, random points
// on the occlusal half): one origin (the paper, 10 layers) is 13 deg off the generator's axis on
// average, up to 26 deg; the paper's fit from the ideal origin (the true axis' exit) is 1.0-1.3 deg
// off. Iterated as here every origin ends at the same axis, within 0.9 deg of the generator's.
// An earlier version moved the origin to the exit of the fitted line itself: that fixed point
// amplifies the fit's own tilt (1.6-2.2 deg); the cross-section centre does not depend on it.

#include <Eigen/Core>

#include <cmath>
#include <memory>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/geodesic/heat_geodesics.h"
#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct IterativeAxisOptions {
    IterativeAxisOptions() { axis.layers = 20; }
    /// The stratification of every fit (layers, heat time). Its first_layer / last_layer are
    /// replaced by fit_fraction.
    AxisOptions axis;
    /// The fit uses the layers whose geodesic distance lies in this occlusal fraction of the
    /// range (0.65 of 20 layers: layers 0-12), in (0, 1].
    double fit_fraction = 0.65;
    int max_iterations = 30;  ///< fits after the first (it converges geometrically, ~0.75 a step)
    /// Settled when one step turns the direction by less than this (radians) ...
    double tolerance_rad = 3.4906585039886593e-4;  // 0.02 degrees
    /// ... and moves the origin by less than this (mm).
    double tolerance_mm = 0.01;
};

struct IterativeAxisResult {
    AxisResult axis;  ///< the last fit: line, layer centres and areas, fit RMS
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< the final origin: the axis' occlusal
                                                       ///< exit through the surface, mm
    /// The centroid of the widest cross-section across the axis (the crown at its height of
    /// contour), on the axis line, mm. NaN when the tooth had no closed cross-section (an open
    /// mesh: then the origin followed the fitted line's own exit).
    Eigen::Vector3d crown_centre = Eigen::Vector3d::Constant(std::nan(""));
    int iterations = 0;      ///< fits after the first
    bool converged = false;  ///< settled within max_iterations
    /// The origin of every fit (the pick first) and the direction each fit gave: #iterations + 1.
    std::vector<Eigen::Vector3d> origins, directions;
};

/// Precomputed tooth (heat operator factorised once, BVH): solve for many picks (the user drags
/// the origin).
class IterativeLongAxis {
  public:
    /// \param tooth closed tooth surface (CT reconstruction), mm
    /// Errors: InvalidInput (empty mesh, non-finite vertex, bad options), SolverFailed.
    [[nodiscard]] static Result<IterativeLongAxis> create(const TriMesh& tooth,
                                                          const IterativeAxisOptions& options = {});

    /// The axis from a pick anywhere on the occlusal half of the crown (within 2 mm of the
    /// surface). Directed occlusally (towards the pick's side).
    /// Where the fitted axis does not leave the surface on the occlusal side (an open or holed
    /// mesh, a crown scan without its root) the origin stays where it was (the pick, or the last
    /// exit) and the iteration stops there, not converged.
    /// Errors: InvalidInput (pick farther than 2 mm from the surface, not finite), SolverFailed.
    [[nodiscard]] Result<IterativeAxisResult> solve(const Eigen::Vector3d& pick) const;

    /// The factorised heat operator of the tooth (e.g. the geodesic field from the final origin
    /// for display, without factorising a second time).
    const HeatGeodesics& heat() const;

    IterativeLongAxis(IterativeLongAxis&&) noexcept;
    IterativeLongAxis& operator=(IterativeLongAxis&&) noexcept;
    ~IterativeLongAxis();

  private:
    IterativeLongAxis();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// One-off. Errors: as IterativeLongAxis::create and solve.
[[nodiscard]] Result<IterativeAxisResult> long_axis_iterative(
    const TriMesh& tooth, const Eigen::Vector3d& pick, const IterativeAxisOptions& options = {});

}  // namespace crownprep::geo
