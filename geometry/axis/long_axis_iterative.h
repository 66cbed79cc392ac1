#pragma once
// A long axis that does not depend on where the user clicks (issue 9). The paper stratifies the
// tooth by the geodesic distance from ONE origin on the crown and fits a line through the layer
// centres: the layers are rings about the line through the origin, so an origin on a cusp tip
// tilts the axis towards that cusp (10-13 degrees on the sample). Here the origin moves: fit the
// axis, put the origin where the fitted axis leaves the crown (its occlusal exit through the
// surface), fit again, until origin and direction settle. The fixed point is the origin on the
// axis itself, which the paper's choice approximates; it does not depend on the first pick.
// Measured on the sample (seeds 1-10, cusp tips, a point 1 mm off a tip, random points on the
// occlusal half): one origin (the paper) is 13 deg off the generator's axis on average, up to
// 26 deg; iterated, every origin ends at the same axis, which is still 1.6-2.2 deg off the
// generator's axis on seeds 9 and 10 (the geodesic layers' own bias: the two roots are not
// symmetric about the crown's axis). Fitting only the middle layers or taking the occlusal cap
// as the heat source moves that bias between 1.5 and 2.3 deg, no better.

#include <Eigen/Core>

#include <memory>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/geodesic/heat_geodesics.h"
#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct IterativeAxisOptions {
    AxisOptions axis;         ///< the stratification (layers, heat time) of every fit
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
    int iterations = 0;                                ///< fits after the first
    bool converged = false;                            ///< settled within max_iterations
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
    /// Errors: InvalidInput (pick farther than 2 mm from the surface, not finite), NotFound (the
    /// fitted axis does not leave the surface on the occlusal side: an open or broken mesh),
    /// SolverFailed.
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
