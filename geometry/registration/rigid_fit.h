#pragma once
// Closed-form least-squares rigid motion between paired point sets (Kabsch / Umeyama without
// scale), shared by landmark alignment and point-to-point ICP.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace crownprep::geo {

/// The rotation + translation T minimising sum_i w_i |T·moving_i - fixed_i|^2 (Kabsch with the
/// determinant fix, so T is a proper rotation even for planar or noisy input). No checks: the caller
/// ensures #moving == #fixed >= 3, weights empty or of the same size and non-negative with a
/// positive sum. Arkun, Huang & Blostein 1987; Umeyama 1991 (without scale).
/// \param moving #N points, mm   \param fixed #N points, mm   \param weights #N or empty (all 1)
Eigen::Isometry3d fit_rigid_transform(const std::vector<Eigen::Vector3d>& moving,
                                      const std::vector<Eigen::Vector3d>& fixed,
                                      const std::vector<double>& weights = {});

/// The angle (radians) of the rotation `a.linear()ᵀ·b.linear()`, robust near 0 and pi.
double rotation_angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace crownprep::geo
