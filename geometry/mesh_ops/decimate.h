#pragma once
// Decimation by quadric-error edge collapses to a target face count (OpenMesh's Decimater with
// ModQuadricT). M. Garland, P. Heckbert, "Surface simplification using quadric error metrics",
// SIGGRAPH 1997.

#include <cstddef>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct DecimateOptions {
    std::size_t target_faces = 0;  ///< stop at this many faces (or fewer collapses remain legal)
    /// Reject a collapse whose quadric error exceeds this (mm, the root of the quadric error);
    /// ≤ 0: no limit, the face count decides.
    double max_error_mm = 0.0;
    /// Reject collapses that turn a face normal by more than this (radians); keeps the surface
    /// from folding over itself.
    double max_normal_flip_rad = 1.0;
};

struct DecimateResult {
    std::size_t faces_before = 0;
    std::size_t faces_after = 0;
    bool reached_target = false;  ///< false when the error limit or topology stopped it earlier
};

/// Collapses edges of `mesh` in order of least quadric error until it has at most
/// `options.target_faces` faces. Collapses that would make the mesh non-manifold or flip a face
/// are refused (OpenMesh's is_collapse_ok), so a closed 2-manifold stays closed and manifold.
/// Deleted elements are garbage-collected at the end (vertex and face handles change); normals
/// are updated. A target at or above the current count leaves the mesh unchanged.
/// Errors: InvalidInput (target_faces == 0 on a non-empty mesh, an empty mesh), Cancelled.
[[nodiscard]] Result<DecimateResult> decimate(TriMesh& mesh, const DecimateOptions& options,
                                              const Progress& progress = {});

}  // namespace crownprep::geo
