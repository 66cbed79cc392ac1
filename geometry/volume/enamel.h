#pragma once
// The enamel of a segmented tooth, from the same CBCT: the laser removes enamel at about half the
// depth per pass of dentine (geometry/laser/tissue_ablation.h), so where the enamel ends decides
// the passes each layer needs. Enamel is the brightest tissue of a dental CBCT (~2800 HU against
// ~1500-1900 for dentine and cortical bone), so it is the part of the tooth at or above an enamel
// threshold: the iso-surface at that threshold in the tooth's box, kept where it lies in the tooth
// (a neighbour's enamel in the same box is left out).

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

struct EnamelOptions {
    double enamel_hu = 2000.0;  ///< the enamel/dentine threshold, HU (between the two tissues)
    /// A component of the iso-surface is enamel of this tooth when at least this fraction of its
    /// vertices lie inside the tooth or within max_outside_mm of its surface ...
    double min_inside_fraction = 0.8;
    double max_outside_mm = 0.3;      ///< (the blur puts the enamel's outer edge near the surface)
    double min_component_mm3 = 0.05;  ///< ... and it encloses at least this volume (noise specks)
};

/// The enamel of `tooth` as one closed mesh (several shells when the enamel is broken, e.g. at
/// the cusps of a worn tooth), outward normals, patient mm (the volume's frame).
/// \param volume  validated CT volume (HU), the one `tooth` was segmented from.
/// \param tooth   the tooth's closed outer surface in the volume's patient frame.
/// Errors: InvalidInput (invalid volume, empty tooth, non-finite options), NotFound (no enamel: no
/// part at or above enamel_hu lies in the tooth, e.g. an uncalibrated scan), Cancelled.
[[nodiscard]] Result<TriMesh> segment_enamel(const Volume& volume, const TriMesh& tooth,
                                             const EnamelOptions& options = {},
                                             const Progress& progress = {});

}  // namespace crownprep::geo
