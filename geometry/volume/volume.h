#pragma once
// Volume: a 3-D image of Hounsfield units on a regular grid placed in patient coordinates (mm),
// the in-memory form of a CT / CBCT series. VoxelGrid is the geometry alone (for masks, distance
// fields and other per-voxel arrays that share a volume's layout).

#include <Eigen/Core>
#include <Eigen/LU>  // inverse() in patient_to_voxel

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/volume/voxel_buffer.h"

namespace crownprep::geo {

/// Largest number of voxels a Volume may hold (2^31, i.e. 4 GiB of int16).
inline constexpr std::size_t kMaxVolumeVoxels = std::size_t{1} << 31;

/// Placement of a regular voxel grid in patient space (mm). Voxel (i, j, k) has its centre at
/// `origin_mm + direction * (spacing_mm ∘ (i, j, k))`. Per-voxel arrays are stored with i fastest,
/// then j, then k (DICOM: i = column, j = row, k = slice).
struct VoxelGrid {
    std::array<int, 3> dims{0, 0, 0};                      ///< voxels along i, j, k
    Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();  ///< voxel pitch along i, j, k (mm)
    Eigen::Vector3d origin_mm =
        Eigen::Vector3d::Zero();  ///< patient position of voxel (0,0,0)'s centre
    Eigen::Matrix3d direction =
        Eigen::Matrix3d::Identity();  ///< columns: patient unit directions of i, j, k

    std::size_t num_voxels() const {
        return dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0
                   ? 0
                   : std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
    }
    /// Linear index of voxel (i, j, k). \pre contains(i, j, k).
    std::size_t index(int i, int j, int k) const {
        return std::size_t(i) +
               std::size_t(dims[0]) * (std::size_t(j) + std::size_t(dims[1]) * std::size_t(k));
    }
    bool contains(int i, int j, int k) const {
        return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
    }
    /// Continuous voxel coordinates (voxel centres at integers) → patient position (mm).
    Eigen::Vector3d voxel_to_patient(const Eigen::Vector3d& ijk) const {
        return origin_mm + direction * spacing_mm.cwiseProduct(ijk);
    }
    /// Patient position (mm) → continuous voxel coordinates. Works for any invertible direction.
    Eigen::Vector3d patient_to_voxel(const Eigen::Vector3d& p) const {
        return (direction.inverse() * (p - origin_mm)).cwiseQuotient(spacing_mm);
    }
    /// The 4x4 affine voxel → patient (homogeneous), for callers that transform many points.
    Eigen::Matrix4d voxel_to_patient_matrix() const;
    /// Patient-space bounding box of the voxel centres.
    BoundingBox bounds() const;
};

/// Checks a grid: dims > 0 and their product ≤ `max_voxels`, spacing finite and > 0, origin
/// finite, direction finite with unit-length (±1e-3) columns and |det| > 0.1 (not degenerate).
/// Errors: InvalidInput (naming the offending field and value).
[[nodiscard]] Result<void> validate_grid(const VoxelGrid& grid,
                                         std::size_t max_voxels = kMaxVolumeVoxels);

/// A CT volume in Hounsfield units (int16), i fastest, then j, then k.
struct Volume {
    std::array<int, 3> dims{0, 0, 0};                      ///< voxels along i, j, k
    Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();  ///< voxel pitch along i, j, k (mm)
    Eigen::Vector3d origin_mm =
        Eigen::Vector3d::Zero();  ///< patient coords of voxel (0,0,0)'s centre
    Eigen::Matrix3d direction =
        Eigen::Matrix3d::Identity();  ///< columns: patient unit directions of i, j, k
                                      ///< (DICOM: IOP row, IOP column, slice step)
    VoxelBuffer hu;                   ///< dims[0]·dims[1]·dims[2] values

    /// The geometry without the samples.
    VoxelGrid grid() const { return VoxelGrid{dims, spacing_mm, origin_mm, direction}; }
    std::size_t num_voxels() const { return grid().num_voxels(); }
    std::size_t index(int i, int j, int k) const { return grid().index(i, j, k); }
    bool contains(int i, int j, int k) const { return grid().contains(i, j, k); }
    /// \pre contains(i, j, k) and hu.size() == num_voxels().
    std::int16_t at(int i, int j, int k) const { return hu[index(i, j, k)]; }
    std::int16_t& at(int i, int j, int k) { return hu[index(i, j, k)]; }
    Eigen::Vector3d voxel_to_patient(const Eigen::Vector3d& ijk) const {
        return grid().voxel_to_patient(ijk);
    }
    Eigen::Vector3d patient_to_voxel(const Eigen::Vector3d& p) const {
        return grid().patient_to_voxel(p);
    }

    /// Trilinear interpolation of HU at patient position `p` (mm). Grid neighbours outside the
    /// volume count as `outside_hu`, so the value fades to it within one voxel of the border.
    /// \pre hu.size() == num_voxels().
    double sample_hu(const Eigen::Vector3d& p, double outside_hu = -1000.0) const;
};

/// A volume with `grid`'s geometry, every voxel set to `fill_hu`.
/// Errors: InvalidInput (see validate_grid).
[[nodiscard]] Result<Volume> make_volume(const VoxelGrid& grid, std::int16_t fill_hu = -1000,
                                         std::size_t max_voxels = kMaxVolumeVoxels);

/// validate_grid plus hu.size() == dims product. Errors: InvalidInput.
[[nodiscard]] Result<void> validate_volume(const Volume& volume,
                                           std::size_t max_voxels = kMaxVolumeVoxels);

}  // namespace crownprep::geo
