#pragma once
// Iso-surface extraction from a voxel grid: marching cubes with a topologically consistent case
// table, so the output is a watertight, vertex-welded, consistently oriented 2-manifold.
//
// Why this table: the classic 15-case Lorensen table resolves the ambiguous faces (two diagonal
// corners above the iso-value, two below) differently in complementary cases, so neighbouring
// cells can disagree and leave holes. Here the 256 cases are generated from one rule applied per
// face: on an ambiguous face the corners at or above the iso-value are always separated (the
// "inside" is 6-connected, the outside 18-connected; Montani, Scateni, Scopigno, "A modified
// look-up table for implicit disambiguation of Marching Cubes", The Visual Computer 10, 1994).
// Since the decision depends only on the four values of the face, both cells sharing it agree.
//
// How it is fast (flying-edges style, Schroeder, Maynard, Geveci, "Flying edges", LDAV 2015, but
// on bit rows): pass 1 packs the "at or above iso" test of every voxel into 64-bit words per x-row
// (SIMD compare, the only full read of the volume); pass 2 counts per row the crossed x/y/z edges
// (popcounts of XORs) and per cell row the triangles (only cells whose corners differ are
// visited); pass 3 prefix-sums rows into vertex and triangle offsets; pass 4 writes every vertex
// once (each crossed grid edge gets exactly one, at its rank in its row) and every triangle.
// Passes 1, 2 and 4 run in parallel over slabs of slices.

#include <cstdint>
#include <span>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

struct IsoSurfaceOptions {
    /// Treat everything outside the grid as `outside_value` (below the iso-value), so a surface
    /// that reaches the border is capped there and the output is closed. Off: the surface stops
    /// open at the outermost voxel centres.
    bool close_at_border = true;
    /// Value assumed outside the grid when close_at_border (HU for a Volume), clamped to at most
    /// iso - 1. The cap lies between the border voxel centre and one voxel beyond it, placed by
    /// linear interpolation like any other crossing (tooth 2800 HU, air -1000, iso 1200: 0.42 voxel
    /// beyond the last centre).
    double outside_value = -1000.0;
    /// Worker threads; 0: std::thread::hardware_concurrency(). Small grids use one.
    int threads = 0;
};

/// Extracts the surface {x : HU(x) = iso_hu} of a CT volume as an indexed triangle soup in patient
/// millimetres (through the volume's origin, direction and spacing).
///
/// Guarantees: every crossed grid edge gets exactly one vertex (linear interpolation of the two
/// voxel values along it, kept 1e-3 voxel away from the voxel centres so no triangle collapses);
/// each triangle lies in one cell; the result is a closed 2-manifold when close_at_border (or when
/// the object does not reach the border); faces are wound so their normals point from values
/// >= iso_hu towards values < iso_hu (outward from a bright tooth), whatever the handedness of
/// `direction`. Voxels exactly equal to iso_hu count as inside.
/// \param volume  #dims HU samples, validated (validate_volume).
/// \param iso_hu  the iso-value (HU), finite.
/// \return positions #V by 3 (mm) and triangles #F by 3; empty when nothing crosses iso_hu.
/// Errors: InvalidInput (invalid volume, non-finite iso), Unsupported (more than 2^32-1
/// vertices), Cancelled.
[[nodiscard]] Result<MeshArrays> extract_iso_surface(const Volume& volume, double iso_hu,
                                                     const IsoSurfaceOptions& options = {},
                                                     const Progress& progress = {});

/// The same over a float field laid out like `grid` (i fastest): distance fields, smoothed masks.
/// \param values  grid.num_voxels() samples. Errors: as above, InvalidInput on a size mismatch.
[[nodiscard]] Result<MeshArrays> extract_iso_surface(const VoxelGrid& grid, std::span<const float> values,
                                                     double iso, const IsoSurfaceOptions& options = {},
                                                     const Progress& progress = {});

/// The same over a uint8 field (binary or soft masks; e.g. iso 0.5 for a 0/1 mask).
[[nodiscard]] Result<MeshArrays> extract_iso_surface(const VoxelGrid& grid,
                                                     std::span<const std::uint8_t> values, double iso,
                                                     const IsoSurfaceOptions& options = {},
                                                     const Progress& progress = {});

}  // namespace crownprep::geo
