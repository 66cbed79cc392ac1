#pragma once
// Voxelising closed triangle meshes onto a VoxelGrid: inside masks (ray parity) and signed
// distance fields that are exact near the surface.

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

/// Inside mask of the closed mesh `mesh`, placed in patient space by `mesh_to_patient`: 1 where the
/// voxel centre is inside, else 0 (grid layout, i fastest). For every (i, j) column a ray is cast
/// along k and the crossings with the triangles (binned by their footprint in the column plane)
/// are counted by parity. Shared edges and vertices are counted exactly once (a canonical edge
/// function with a tie-break rule), so rays through vertices do not leak. Columns with an odd number
/// of crossings (holes, non-manifold input) drop their last crossing; their count goes to `report`.
/// Works for any grid direction. O(#voxels + Σ triangle footprints).
/// Errors: InvalidInput (bad grid, empty mesh, non-finite vertex).
[[nodiscard]] Result<std::vector<std::uint8_t>> voxelize_mesh(const TriMesh& mesh,
                                                              const Eigen::Isometry3d& mesh_to_patient,
                                                              const VoxelGrid& grid, Report* report = nullptr);

struct SignedDistanceOptions {
    /// Voxels whose approximate distance is within this band (mm) get the exact point-to-triangle
    /// distance; <= 0 picks 1.5 voxels.
    double band_mm = 0;
    /// Only the depth inside: neither the outside's distance transform nor the band's exact
    /// distances are computed (nine tenths of the cost). Inside voxels get the transform's value at
    /// every depth, outside voxels +half a voxel (their sign only). Wherever this value lies deeper
    /// inside than the band it equals the full field's (e.g. an offset surface far inside).
    bool inside_depth_only = false;
};

/// The width (mm) of the exact band signed_distance_field uses on `grid` with `options`.
double signed_distance_band_mm(const VoxelGrid& grid, const SignedDistanceOptions& options);

/// Signed distance (mm; negative inside) from every voxel centre to the mesh surface. Exact
/// (closest point on the triangles) within `band_mm` of the surface; farther out, the distance to
/// the nearest voxel centre on the other side minus half a voxel (from an exact EDT), which is
/// accurate to about a voxel. The sign comes from voxelize_mesh, so `sd < 0` ⇔ mask = 1.
/// Errors: those of voxelize_mesh.
[[nodiscard]] Result<std::vector<float>> signed_distance_field(const TriMesh& mesh,
                                                               const Eigen::Isometry3d& mesh_to_patient,
                                                               const VoxelGrid& grid,
                                                               const SignedDistanceOptions& options = {},
                                                               Report* report = nullptr);

}  // namespace crownprep::geo
