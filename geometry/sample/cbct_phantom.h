#pragma once
// A synthetic dental CBCT of a generated molar: tooth (enamel, dentin, pulp), periodontal
// ligament, alveolar bone (cortical shell, cancellous core), gingiva / soft tissue and air, with
// partial-volume edges, a Gaussian point-spread function and Gaussian noise. Ground truth for the
// volume → surface pipeline (iso-surface, CT-to-scan registration).

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <functional>

#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/sample/molar.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

/// Tissue values (HU) of a typical dental CBCT after calibration.
struct CbctTissueHu {
    double air = -1000;
    double soft_tissue = 40;     ///< gingiva, mucosa
    double pdl = 50;             ///< periodontal ligament
    double cancellous_bone = 550;
    double cortical_bone = 1400;
    double dentin = 1700;        ///< dentin and cementum
    double enamel = 2800;
    double pulp = 60;
};

struct CbctPhantomOptions {
    double voxel_mm = 0.25;      ///< isotropic voxel size
    double margin_mm = 4.0;      ///< grid margin around the tooth's CT-frame bounding box
    CbctTissueHu hu;
    double pdl_width_mm = 0.2;           ///< ligament gap around the roots below the alveolar crest
    double crest_below_cej_mm = 1.75;    ///< alveolar crest height below the CEJ (follows its scallop)
    double cortical_mm = 1.0;            ///< cortical shell on the buccal, lingual and crestal bone faces
    double bone_margin_mm = 1.0;         ///< ridge half-width beyond the tooth's buccolingual half-width
    double soft_tissue_mm = 2.0;         ///< mucosa over the buccal and lingual bone faces
    double gingiva_above_cej_mm = 1.0;   ///< gingival level when the anatomy has no gingival margin
    double enamel_taper_mm = 2.0;        ///< built-in rule: enamel thins to 0 over this height above the CEJ
    /// Enamel rule: true when a point inside the tooth (scan frame, mm) `depth_mm` below the tooth
    /// surface is enamel. Empty: when the anatomy carries its analytic model (`shape`, set by
    /// make_molar) `depth_mm < anatomy.enamel_thickness_at(p)`; otherwise (a hand-built anatomy) a
    /// built-in rule: enamel above the CEJ polyline (scan-z height at the point's angle about the
    /// axis), params.enamel_thickness_mm thick, tapering to 0 at the CEJ over enamel_taper_mm.
    std::function<bool(const Eigen::Vector3d& p_scan_mm, double depth_mm)> is_enamel;
    /// Gaussian PSF sigma (mm). 0.15 mm (FWHM 0.35 mm) is typical of a 0.25 mm-voxel dental CBCT.
    double blur_sigma_mm = 0.15;
    double noise_hu = 25;        ///< white Gaussian noise std dev, added after the blur
    std::uint64_t seed = 1;      ///< noise seed (own splitmix64 + Box–Muller: same numbers everywhere)
    std::size_t max_voxels = std::size_t{1} << 27;
};

/// Renders the CBCT of `anatomy` in the CT frame (DICOM patient coordinates), where a scan-frame
/// point p sits at `scan_to_ct * p`. The grid is axis-aligned in the CT frame (direction =
/// identity), spacing voxel_mm, covering the tooth's CT bounding box plus margin_mm. Tooth edges are
/// partial-volume: voxel values blend the inner and outer tissue by a one-voxel ramp of the exact
/// signed distance to the tooth (and pulp) mesh, so that after the blur the iso-surface at the
/// midpoint between the two tissue values lies on the mesh to well under a third of a voxel
/// (without noise). The bone is a ridge along the scan x axis (mesiodistal) around the roots; the
/// tooth, pulp, CEJ and gingival_margin of `anatomy` are used, nothing else.
/// Errors: InvalidInput (empty or open tooth mesh, bad options or transform, grid over max_voxels),
/// Cancelled.
[[nodiscard]] Result<Volume> synthesize_cbct(const MolarAnatomy& anatomy, const Eigen::Isometry3d& scan_to_ct,
                                             const CbctPhantomOptions& options = {},
                                             const Progress& progress = {});

}  // namespace crownprep::geo
