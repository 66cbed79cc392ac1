#pragma once
// The built-in sample: a procedurally generated mandibular first molar (FDI 36) with ground truth,
// deterministic per seed and varied across seeds. Used by the `sample` subcommand, the tests and
// the study. Frame ("scan frame", mm): +z occlusal, +x mesial, +y lingual, origin near the centre of
// the cemento-enamel junction. Per seed the tooth may be tilted/rotated a few degrees in this frame.

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

namespace detail {
class ToothShape;  // the analytic model behind the sample (geometry/sample/tooth_shape.h)
}

/// Morphology of one generated molar; `molar_params_from_seed` draws it within natural ranges.
struct MolarParams {
    std::uint64_t seed = 1;
    double mesiodistal_mm = 11.0;      ///< crown length, natural range ~10.3-11.8
    double buccolingual_mm = 10.0;     ///< crown width, ~9.5-10.8
    double crown_height_mm = 7.5;      ///< CEJ (buccal) to highest cusp tip, ~6.8-8.0
    double root_length_mm = 13.5;      ///< CEJ to apex, ~12.5-14.5
    std::array<double, 5> cusp_height_mm{};  ///< MB, DB, D, ML, DL cusp heights above the fossa (all 0: canonical)
    double crown_tilt_rad = 0.0;       ///< tilt of the long axis away from +z
    double crown_rotation_rad = 0.0;   ///< rotation about +z
    double enamel_thickness_mm = 1.5;  ///< occlusal enamel (thinner towards the CEJ)
};

/// Draws natural variation for `seed` (seed 1 is the canonical sample).
MolarParams molar_params_from_seed(std::uint64_t seed);

/// The generated tooth and everything known about it, in the scan frame.
struct MolarAnatomy {
    MolarParams params;
    TriMesh tooth;                              ///< closed outer surface: crown + two roots
    TriMesh pulp;                               ///< closed pulp chamber + canals, inside `tooth`
    std::vector<Eigen::Vector3d> cej;           ///< closed cemento-enamel junction polyline on `tooth`
    std::vector<Eigen::Vector3d> gingival_margin;  ///< closed polyline on `tooth` where the gingiva meets it
    Eigen::Vector3d axis_origin = Eigen::Vector3d::Zero();     ///< a point on the long axis
    Eigen::Vector3d axis_direction = Eigen::Vector3d::UnitZ(); ///< unit, pointing occlusally
    /// 4 non-coplanar anatomical points on the crown surface, in the order MB cusp tip, DB cusp
    /// tip, ML cusp tip, central fossa (the points a clinician picks on both CT and scan).
    std::array<Eigen::Vector3d, 4> landmarks{};
    /// The rigid motion from the tooth's own frame (long axis = +z, +x mesial, +y lingual, origin
    /// at the CEJ centre) to the scan frame: crown_tilt_rad about a mesio-lingual tilt axis, then
    /// crown_rotation_rad about +z.
    Eigen::Isometry3d local_to_scan = Eigen::Isometry3d::Identity();
    /// The analytic model `make_molar` built (shared, immutable); rebuilt from `params` when null.
    std::shared_ptr<const detail::ToothShape> shape;

    /// Enamel depth (mm) for a point inside the tooth: > 0 in the enamel layer. Used by the CBCT phantom.
    /// Precisely: the expected enamel thickness near `p` (scan frame, mm): params.enamel_thickness_mm
    /// under the cusps and fossa, thinning to 0 at the CEJ, 0 below it. A point inside the tooth
    /// is enamel when its distance to the outer surface is below this value.
    double enamel_thickness_at(const Eigen::Vector3d& p) const;
    /// True when `p` lies coronal to the CEJ (enamel may exist there).
    bool above_cej(const Eigen::Vector3d& p) const;
};

/// Builds the tooth for `params`. Errors: InvalidInput (parameters out of range), Cancelled.
[[nodiscard]] Result<MolarAnatomy> make_molar(const MolarParams& params, const Progress& progress = {});

struct ScanOptions {
    double edge_mm = 0.1;        ///< target edge length of the scan mesh
    double noise_mm = 0.010;     ///< scanner noise (std dev along the normal)
    bool neighbours = true;      ///< add stumps of the second premolar and second molar
    std::uint64_t seed = 1;      ///< noise seed
};

/// The dental model scan a lab scanner would give: the crown above the gingiva joined to the
/// gingival surface around it (and neighbour stumps), open at the cut base, >= 100k triangles.
/// Errors: InvalidInput, Cancelled.
[[nodiscard]] Result<TriMesh> make_scan(const MolarAnatomy& anatomy, const ScanOptions& options,
                                        const Progress& progress = {});

}  // namespace crownprep::geo
