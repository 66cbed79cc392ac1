#pragma once
// The preparation evaluator (stage 10; paper: "Parameter evaluation of full crown preparation",
// Fig 9): measures a full-crown preparation from the original and the prepared meshes alone, so it
// judges a preparation made by anyone (this program's designer, another CAD, a scanned physical
// preparation) and shares no code path with the design it checks.
//
// The axis found this way is the inner margin's (the paper's); it need not be the axis a design
// was made with. On the sample molars the two differ by 1.3–1.6° (a scalloped margin is not
// symmetric about the tooth's axis): the convergence is insensitive to that to first order, the
// shoulder width to second order, but the occlusal depth along a tilted axis on sloped cusps
// differs by up to ~0.07 mm. Give EvaluateOptions::axis to measure in the design's own frame.
//
// Method:
//  1. The untouched root: prepared-mesh vertices within a tolerance of the original surface. The
//     border of the largest changed region is the outer margin of the shoulder.
//  2. Axis: a first estimate from the outer margin's vector area (geo::axis_from_shoulder_margin);
//     then cross-sections around it find the inner turning point of the shoulder; the axis of the
//     inner margin (the paper's method: the integral of the normals of the lines from the curve
//     points to the centre) replaces it; repeated until it settles. A given axis or a manual inner
//     margin skip the iteration.
//  3. Sections: for each direction about the axis (every section step), the plane through the
//     outer margin point that contains the axis direction and the margin outline's normal there,
//     i.e. perpendicular to the outline (on a round tooth the paper's plane through the axis). On
//     the profile, lines fitted to the root, ledge, wall and occlusal surface give the outer
//     margin, the inner turning point and the occlusal boundary feature point (shoulder_profile.h).
//     Shoulder width = horizontal distance margin → inner turning point; wall angle = wall line vs
//     axis; convergence = the sum of the two opposite walls' angles (the total taper).
//  4. Occlusal reduction: a uniform grid in the plane ⊥ axis inside the occlusal boundary (inset),
//     rays parallel to the axis, depth = distance between the hits on the two surfaces.
//  5. Beyond the paper: the whole circumference, the reduction-thickness and undercut maps, margin
//     continuity, volumes, the distance to the pulp.

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/design_values.h"
#include "geometry/evaluate/evaluation.h"
#include "geometry/evaluate/shoulder_profile.h"

namespace crownprep::geo {

class TriangleBvh;

struct EvaluateOptions {
    /// Use this axis (origin on the axis, direction occlusal) instead of finding one.
    std::optional<Axis> axis;
    /// A manually traced inner margin of the shoulder (closed loop, mm): the axis comes from it
    /// (the paper's manual extraction) instead of the automatic inner margin. Ignored with `axis`.
    std::optional<std::vector<Eigen::Vector3d>> inner_margin;
    /// Design targets: with them every parameter also gets absolute-error statistics.
    std::optional<DesignValues> design;
    /// Direction of angle 0 about the axis (e.g. mesial); projected ⊥ axis. Default world +x.
    std::optional<Eigen::Vector3d> reference_direction;

    /// Vertices of the prepared mesh closer than this to the original surface are untouched;
    /// 0 estimates it from the data (estimate_unchanged_tolerance: 0.01 mm for an exact root,
    /// 5 σ of the noise of a scan).
    double unchanged_tolerance_mm = 0.0;
    /// Angle between consecutive sections (the axis iteration and the inner margin use all of
    /// them). Must divide 60°.
    double section_step_rad = 5.0 * 3.14159265358979323846 / 180.0;
    /// The circumference statistics use every section at a multiple of this (a multiple of the
    /// section step).
    double circumference_step_rad = 10.0 * 3.14159265358979323846 / 180.0;
    double outline_chord_mm = 0.75;    ///< chord for the outline normal (see MarginOutline)
    double occlusal_spacing_mm = 0.2;  ///< grid spacing of the occlusal samples
    /// Samples keep at least this distance (⊥ axis) inside the occlusal boundary, off the rounded
    /// occlusal-axial line angle.
    double occlusal_inset_mm = 0.5;
    int max_axis_iterations = 8;
    /// The iteration stops when the axis turns less than this (0.011°: the convergence is
    /// insensitive to the axis to first order, the width and the depth to second order).
    double axis_tolerance_rad = 2e-4;
    bool compute_maps = true;  ///< thickness and undercut maps (per vertex)
    int threads = 1;           ///< for the per-vertex distances and the sections
    ProfileOptions profile;
};

/// Precomputed original tooth (and pulp): its BVH and volume, reused for every evaluation of a
/// preparation of it (the live design slider). Evaluations are const and thread-safe.
class PreparationEvaluator {
  public:
    /// `original`: the tooth before preparation, closed. `pulp`: optional closed pulp surface.
    /// Errors: InvalidInput (empty, non-finite or open mesh, naming which).
    [[nodiscard]] static Result<PreparationEvaluator> create(const TriMesh& original,
                                                             const TriMesh* pulp = nullptr);

    /// Measures `prepared` against the original.
    /// Errors: InvalidInput (empty, non-finite or open prepared mesh; nothing prepared; no shared
    /// untouched surface: unrelated or unregistered meshes; a zero axis direction; bad options),
    /// NotFound (no shoulder recognised in enough sections, or no occlusal sample), Cancelled.
    [[nodiscard]] Result<Evaluation> evaluate(const TriMesh& prepared,
                                              const EvaluateOptions& options = {},
                                              const Progress& progress = {}) const;

    PreparationEvaluator(PreparationEvaluator&&) noexcept;
    PreparationEvaluator& operator=(PreparationEvaluator&&) noexcept;
    ~PreparationEvaluator();

  private:
    PreparationEvaluator();
    struct Data;
    std::unique_ptr<Data> d_;
};

/// One-off: PreparationEvaluator::create(original, pulp) then evaluate(prepared, options).
/// Errors: as those two.
[[nodiscard]] Result<Evaluation> evaluate_preparation(const TriMesh& original,
                                                      const TriMesh& prepared,
                                                      const EvaluateOptions& options = {},
                                                      const TriMesh* pulp = nullptr,
                                                      const Progress& progress = {});

/// Signed volume of a closed, outward-oriented mesh (divergence theorem), mm³.
double signed_volume(const MeshArrays& mesh);

}  // namespace crownprep::geo
