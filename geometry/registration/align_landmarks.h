#pragma once
// Landmark alignment: the rigid motion that best maps picked points on one surface onto the
// corresponding picks on another (stage 5, initial registration; paper: "four corresponding
// non-collinear points ... alignment of feature points").

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

/// Checks applied to the picks before solving.
struct LandmarkOptions {
    /// Two picks of the same set closer than this are the same pick (mm).
    double min_separation_mm = 0.05;
    /// Ratio s2/s1 of the singular values of the centred points below which they are collinear.
    double min_spread_ratio = 0.02;
    /// A pair whose distances to the other pairs differ by more than this between the two sets
    /// is suspect (mm): rigid motions preserve distances, careful picks are good to ~0.5 mm. Such
    /// picks are still aligned (ICP refines a sloppy start); the report names the worst pair.
    double max_distance_mismatch_mm = 1.5;
};

/// What the alignment left over.
struct LandmarkReport {
    std::vector<double> residuals_mm;  ///< #N: |T·moving_i - fixed_i|, mm
    double rms_mm = 0.0;               ///< root mean square of residuals_mm
    double max_residual_mm = 0.0;
    int worst_pair = -1;  ///< 0-based index of the largest residual
    /// 0-based index of the pair whose distances to the others disagree most between the two
    /// sets, when some disagreement exceeds LandmarkOptions::max_distance_mismatch_mm; else -1.
    int inconsistent_pair = -1;
    /// The largest |d_moving(i, j) - d_fixed(i, j)| over all pairs i, j, mm.
    double max_distance_mismatch_mm = 0.0;
    /// What the user should know (the inconsistent pair, numbered from 1), de-duplicated; empty
    /// when the picks agree.
    std::vector<std::string> warnings;
};

/// Least-squares rigid motion (rotation + translation, no scale) mapping `moving[i]` onto
/// `fixed[i]`: closed-form Kabsch/Umeyama with the determinant fix.
/// Only degenerate picks are refused. Inconsistent ones (a pair whose distances to the others
/// differ between the two sets by more than max_distance_mismatch_mm: a sloppy or a wrong pick)
/// are aligned all the same, and `report` names the worst pair in a warning: from picks 1-1.5 mm
/// off, ICP still converges to the same answer as from good ones.
/// Messages number the picks from 1, as the user sees them ("moving point 3 duplicates point 1").
/// \param moving #N picks on the moving surface (e.g. CT tooth), mm
/// \param fixed  #N corresponding picks on the fixed surface (e.g. scan crown), mm; N >= 3
/// \param report optional residuals per pair, their RMS and the warnings
/// \return T with T·moving ≈ fixed
/// Errors: InvalidInput (fewer than 3 pairs, mismatched counts, non-finite, duplicated pick,
///         nearly collinear picks).
[[nodiscard]] Result<Eigen::Isometry3d> align_landmarks(const std::vector<Eigen::Vector3d>& moving,
                                                        const std::vector<Eigen::Vector3d>& fixed,
                                                        LandmarkReport* report = nullptr,
                                                        const LandmarkOptions& options = {});

}  // namespace crownprep::geo
