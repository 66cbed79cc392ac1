#pragma once
// Orthogonal slices of a CT volume and the contours meshes leave on them (the slice panes of the
// viewer: "how do scan and CBCT agree here?"). Slices run along the volume's own voxel axes, so
// they are exact voxel rows without resampling.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

/// Which voxel index a slice holds fixed, and which two span the image (u = columns, v = rows).
enum class SliceAxis {
    Axial = 0,     ///< k fixed; u = i, v = j
    Coronal = 1,   ///< j fixed; u = i, v = k
    Sagittal = 2,  ///< i fixed; u = j, v = k
};

/// The voxel index that `axis` holds fixed (2 for axial, 1 for coronal, 0 for sagittal), and the
/// ones along the image's u and v.
int fixed_index_of(SliceAxis axis);
std::array<int, 2> image_indices_of(SliceAxis axis);

/// One slice: width×height HU values, row v = 0 first; pixel (u, v) is voxel (u, v) in the
/// axis's image indices.
struct SliceImage {
    int width = 0, height = 0;
    double pixel_mm_u = 1.0, pixel_mm_v = 1.0;  ///< voxel pitch along u and v
    std::vector<std::int16_t> hu;
};

/// Slice `index` (clamped to the volume) along `axis`. \pre validate_volume(volume).
SliceImage extract_slice(const Volume& volume, SliceAxis axis, int index);

/// Patient positions (mm) of the slice rectangle's corners, at the outer voxel edges:
/// (u, v) = (-½, -½), (W-½, -½), (W-½, H-½), (-½, H-½).
std::array<Eigen::Vector3d, 4> slice_corners(const VoxelGrid& grid, SliceAxis axis, int index);

/// Line segments (pairs of points in continuous slice pixel coordinates, voxel centres at
/// integers) where `mesh`, placed in patient space by `mesh_to_patient`, crosses the plane of
/// slice `index`. Triangles touching the plane only at a vertex or lying in it are skipped.
/// \param voxel_positions  mesh vertices already in continuous voxel coordinates (see
///        to_voxel_coordinates), so scrolling does not re-transform the mesh.
std::vector<Eigen::Vector2f> slice_contour(
    const std::vector<Eigen::Vector3f>& voxel_positions,
    const std::vector<std::array<std::uint32_t, 3>>& triangles, SliceAxis axis, int index);

/// Mesh vertices mapped by `mesh_to_patient` then into `grid`'s continuous voxel coordinates.
std::vector<Eigen::Vector3f> to_voxel_coordinates(const MeshArrays& mesh,
                                                  const Eigen::Isometry3d& mesh_to_patient,
                                                  const VoxelGrid& grid);

}  // namespace crownprep::geo
