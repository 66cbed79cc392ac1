#pragma once
// The occlusal direction of a dental surface in whatever frame it came in: the unit vector from
// the cervix (the roots, the model base) towards the chewing surface. The sample scan is +z
// occlusal, real lab and intraoral scans are not (the SJTU arch is +y): the case stores this
// direction, the view presets look along it and later stages take their defaults from it.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

/// Which property of the surface fixed the direction.
enum class OcclusalCue {
    /// The surface is open and its largest boundary loop is its base: a scan's cut rim, a crown's
    /// cervical opening. The axis is the loop's normal (its vector area); the surface lies on the
    /// occlusal side of it.
    OpenBase,
    /// Several separate teeth (an arch of closed crown shells) laid out flat: the axis is the
    /// normal of the layout's best-fit plane (its smallest principal axis), signed towards the
    /// side with the cusp relief.
    ArchPlane,
    /// One closed piece (a segmented molar crown, a stone model) that is much flatter along one
    /// principal axis than along the others: that axis, signed towards the side with the cusp
    /// relief (the cervical side is smooth: a cap, a model base).
    CuspSide,
};

/// A readable name ("open base", "arch plane", "cusp side"), for messages and JSON.
const char* to_string(OcclusalCue cue);

/// When the cusp-tip plane replaces the cue's axis.
enum class CuspRefinement {
    Never,
    /// Closed surfaces only (ArchPlane, CuspSide): their principal axis is a coarse guess and the
    /// plane of the cusp tips is the occlusal plane of dentistry. An open scan keeps its base's
    /// axis: a model's base and a scan's rim are cut parallel to the occlusal plane (the sample
    /// scan: 0.1-0.7 deg from +z, its cusp tips' plane 4-6 deg, the molar being tilted).
    ClosedOnly,
    /// Also open surfaces: better for a lone crown with an oblique cervical opening (molaR's
    /// tooth: 16 deg from +z by its opening, 11 deg by its cusp tips).
    Always,
};

struct OcclusalOptions {
    /// Refine the axis with the plane through the cusp tips: local height maxima within
    /// `cusp_radius_mm` in occlusal view, in the upper 40 % of each tooth. Kept only when at
    /// least 3 tips are found that do not lie along a line, and their plane lies within
    /// `max_refinement_rad` of the cue's axis.
    CuspRefinement refinement = CuspRefinement::ClosedOnly;
    double cusp_radius_mm = 2.0;  ///< at most; smaller for small pieces (15 % of their size)
    double max_refinement_rad = 0.4363323129985824;  ///< 25 degrees
};

/// The estimate and how sure it is.
struct OcclusalDirection {
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit, towards the chewing surface
    /// 0..1: how strong the cue's axis is (a large opening; a flat layout or piece) times how
    /// clear the occlusal side is (the surface all on one side of its opening; the cusp relief on
    /// one side against the other). Below kLowOcclusalConfidence the caller should ask the user
    /// to confirm or flip the direction.
    double confidence = 0.0;
    OcclusalCue cue = OcclusalCue::OpenBase;
    Eigen::Vector3d base_point = Eigen::Vector3d::Zero();       ///< a point of the base plane, mm
    Eigen::Vector3d base_direction = Eigen::Vector3d::UnitZ();  ///< the cue's axis, signed
    /// The cusp tips the refinement used (empty when it was off or did not apply), mm.
    std::vector<Eigen::Vector3d> cusp_tips;
    bool refined = false;         ///< `direction` is the cusp-tip plane's normal
    double refinement_rad = 0.0;  ///< angle between base_direction and direction
    std::size_t components = 0;   ///< connected pieces of the surface that took part
    std::string summary;          ///< one line for the log: cue, figures, confidence
};

/// Confidence below which an estimate is a guess to confirm.
inline constexpr double kLowOcclusalConfidence = 0.5;

/// Estimates the occlusal direction of a dental scan, an arch of crowns or a single crown.
///
/// Method, by the first cue that applies:
///   - the largest piece is open (a scan, a crown open at the cervix): OpenBase from its largest
///     boundary loop, signed by the side of the loop's plane the surface lies on (so the face
///     orientation never matters);
///   - closed pieces: the smallest principal axis of the whole surface (area-weighted), ArchPlane
///     when several teeth lie in a flat layout (extent ratio < 0.15), CuspSide for one flattish
///     piece; signed towards the side whose local height maxima stand out most (the cusps; the
///     cervical side of a crown shell or a model base is smooth): the sum over the tips found
///     looking from that side of (tip height - mean height within the cusp radius).
/// Then the cusp-tip plane may refine the axis (see CuspRefinement).
/// An ambiguous case returns a low confidence rather than an error: a flat square has an axis
/// but no occlusal side (confidence 0); a front tooth's crown alone has no flat principal axis.
/// Measured on ../shared/data: the SJTU lower arches within 1 deg of +y; molaR's tooth 11 deg
/// from +z (its cervical cut is oblique); single SJTU molar crowns 5-30 deg from the arch's +y
/// (the crowns are inclined in the arch); the sample scans within 1 deg of +z.
/// \param scan the surface, mm, any frame; several components allowed
/// Errors: InvalidInput (no faces, non-finite vertex, zero area, options out of range),
///         NotFound (closed pieces without a flat principal axis or cusp relief, such as a
///         sphere, a cube or a front tooth's crown: set the direction by hand).
[[nodiscard]] Result<OcclusalDirection> estimate_occlusal_direction(
    const TriMesh& scan, const OcclusalOptions& options = {});

/// The same on flat arrays (#V positions, #F triangles with indices in range), mm.
[[nodiscard]] Result<OcclusalDirection> estimate_occlusal_direction(
    const MeshArrays& scan, const OcclusalOptions& options = {});

}  // namespace crownprep::geo
