#pragma once
// Exact Euclidean distance transform of a voxel mask (separable, linear time).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

/// Squared Euclidean distance (mm²) from every voxel centre to the nearest voxel centre whose
/// `mask` value is non-zero: 0 on the mask, +infinity everywhere when the mask is empty.
/// `mask` has dims[0]·dims[1]·dims[2] entries, i fastest (the Volume layout); `spacing_mm` may be
/// anisotropic. O(#voxels) time.
/// Reference: P. F. Felzenszwalb, D. P. Huttenlocher, "Distance Transforms of Sampled Functions",
/// Theory of Computing 8 (2012).
/// Errors: InvalidInput (mask size ≠ dims product, dims ≤ 0, spacing not finite positive).
[[nodiscard]] Result<std::vector<double>> squared_distance_transform(const std::vector<std::uint8_t>& mask,
                                                                     const std::array<int, 3>& dims,
                                                                     const Eigen::Vector3d& spacing_mm);

}  // namespace crownprep::geo
