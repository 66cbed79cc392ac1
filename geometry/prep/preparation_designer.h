#pragma once
// Parametric full-crown preparation design (stage 9; paper: "Parametric design of full crown
// preparation", Figs 6-8), made exact by construction. Everything happens in the axis frame (z
// along the long axis, occlusal +):
//  - root: the tooth below the margin, unchanged (geo::cut_along_polyline); its boundary
//    vertices are the margin the prepared crown starts from, shared vertex for vertex;
//  - shoulder: from every margin point a ledge perpendicular to the axis, inward along the
//    margin outline's normal by the shoulder width (this is the exact result of the paper's
//    feature-classified offset plus variational-implicit hole filling of the shoulder gap); a
//    chamfer or rounded shoulder replaces the internal corner by an arc;
//  - occlusal: the original occlusal surface (the part seen from above along the axis) shifted by
//    -reduction along the axis, optionally smoothed (fissure smoothing), so the reduction is
//    exact along the axis everywhere at smoothing 0;
//  - occlusal boundary: the paper's Δl search (Fig 7): from the shoulder's inner point A move Δl
//    inward perpendicular to the axis, project parallel to the axis onto the reduced occlusal
//    surface to A', and adjust Δl until the angle of AA' to the axis is half the convergence
//    (a march that brackets the first crossing, then bisection);
//  - axial surface: bands of triangles between the shoulder's inner loop and the occlusal
//    boundary, along the convergence direction (the paper's band stitching); each generator leans
//    inward by half the convergence in the plane of the axis and the outline normal; generators
//    are added between margin points where the occlusal boundary curves, so the wall meets the
//    cap within 1 µm of the ideal ruled surface;
//  - occlusal cap: the reduced occlusal surface cut exactly along the occlusal boundary.
// The result is one closed, manifold, outward-oriented prepared tooth in flat arrays, with a
// region label per triangle. PreparationDesigner::create precomputes everything that does not
// depend on the parameters; design() is the live slider path.

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/prep/preparation_params.h"

namespace crownprep::geo {

/// What the design starts from. The meshes are read during create() only.
struct PreparationInput {
    /// Closed, manifold, outward-oriented tooth (mm): in practice the fused tooth, crown + roots
    /// (a closed crown alone works too: its bottom is then the "root").
    const TriMesh* tooth = nullptr;
    /// Closed margin loop on the tooth surface (#P by 3, mm, ~0.1-0.2 mm spacing, last point
    /// joins the first), e.g. from geometry/margin or the sample's gingival margin.
    std::vector<Eigen::Vector3d> margin;
    /// The long axis (geometry/axis): through the margin loop, direction pointing occlusally.
    Axis axis;
    /// Optional closed pulp mesh inside the tooth: enables the dentine-thickness report and the
    /// refusal of a design that opens the pulp.
    const TriMesh* pulp = nullptr;
    /// Optional anatomical directions (unit, roughly perpendicular to the axis) to name places in
    /// messages ("mesio-buccal pulp horn"); without them places are given by azimuth.
    std::optional<Eigen::Vector3d> mesial_direction;
    std::optional<Eigen::Vector3d> lingual_direction;
};

/// Which part of the preparation a triangle belongs to.
enum class PrepRegion : std::uint8_t {
    Root = 0,      ///< unchanged tooth below the margin
    Shoulder = 1,  ///< the ledge, with the chamfer or rounded-shoulder arc
    Axial = 2,     ///< the convergent axial wall, with the axio-occlusal line-angle rounding
    Occlusal = 3,  ///< the reduced occlusal surface
};
const char* to_string(PrepRegion region);

/// Remaining dentine between the preparation and the pulp.
struct PulpClearance {
    double min_thickness_mm = 0.0;  ///< smallest distance from the prepared surface to the pulp
    Eigen::Vector3d where = Eigen::Vector3d::Zero();  ///< the point of the preparation there (mm)
    PrepRegion region = PrepRegion::Occlusal;         ///< the region it lies in
    std::string place;  ///< e.g. "mesio-buccal pulp horn" (occlusal), "distal axial wall"
    /// Per vertex of the design mesh, the distance to the pulp (mm, from a 0.2 mm grid, accurate to
    /// ~0.01 mm; clamped to [0, 3]: 3 means "3 mm or more"), for a colour map.
    std::vector<float> per_vertex_mm;
    double warning_threshold_mm = 0.5;
    std::size_t vertices_below_warning = 0;
};

/// Design-side figures (what the construction produced; the tests measure them independently).
struct PreparationFigures {
    std::size_t generators = 0;           ///< axial-wall generators (margin points + inserted)
    std::size_t inserted_generators = 0;  ///< added where the occlusal boundary curves
    double min_abutment_height_mm =
        0.0;  ///< along the axis from the margin to the occlusal boundary
    double max_abutment_height_mm = 0.0;
    double min_wall_height_mm = 0.0;  ///< straight part of the axial wall, along the axis
    double occlusal_area_mm2 = 0.0;   ///< area of the prepared occlusal surface
    double original_volume_mm3 = 0.0;
    double prepared_volume_mm3 = 0.0;
    double removed_volume_mm3 = 0.0;
    /// How far the fissure smoothing moved the occlusal surface along the axis (mm): the
    /// deviation of the occlusal depth from the reduction it causes (0 at smoothing 0).
    double smoothing_max_shift_mm = 0.0;
    double smoothing_mean_shift_mm = 0.0;
};

/// The prepared tooth.
struct PreparationDesign {
    /// Closed, manifold, outward-oriented prepared tooth (mm, the input's frame): the root's
    /// vertices and triangles first (unchanged, in the cut's order), then the prepared crown.
    MeshArrays mesh;
    std::vector<PrepRegion> face_regions;  ///< #F, one per triangle of `mesh`
    /// The margin: indices into mesh.positions (the root's boundary), counter-clockwise seen
    /// from occlusal, and their positions.
    std::vector<std::uint32_t> margin_vertices;
    std::vector<Eigen::Vector3d> margin_loop;
    /// Per margin point, the virtual sharp internal corner of the shoulder (the inner shoulder
    /// line; for a sharp shoulder the ledge's inner edge), mm.
    std::vector<Eigen::Vector3d> inner_shoulder_loop;
    /// The boundary of the prepared occlusal surface (the cap's boundary, counter-clockwise), mm.
    std::vector<Eigen::Vector3d> occlusal_boundary_loop;
    /// The parameters this design was made with and its axis.
    PreparationParams params;
    Axis axis;
    PreparationFigures figures;
    std::optional<PulpClearance> pulp;  ///< when the input has a pulp
    Report report;                      ///< warnings (thin dentine, short abutment)
};

/// Precomputed preparation design for one tooth, margin and axis: the interactive path. create()
/// does the work that does not depend on the parameters (the cut along the margin, the outline
/// frames, the occlusal height field and its bucket grid, the BVH, the pulp distance grid);
/// design() builds a preparation from parameters in milliseconds. A changed margin height cuts
/// the tooth again (hundreds of ms), then stays cached, as does the last fissure smoothing.
/// Not thread-safe (design() updates those caches): one designer per thread.
class PreparationDesigner {
  public:
    /// Errors: InvalidInput (no tooth or an empty, open or inside-out one; fewer than 3 margin
    /// points or non-finite ones; a margin off the surface or not closed; an axis with a zero or
    /// non-finite direction or not through the margin loop; a margin outline that is not
    /// star-shaped about the axis; an open pulp mesh), Cancelled, Internal.
    [[nodiscard]] static Result<PreparationDesigner> create(const PreparationInput& input,
                                                            const Progress& progress = {});

    /// The prepared tooth for `params`.
    /// Errors: InvalidInput (params out of range, naming the field; a shoulder wider than the tooth
    /// allows; an occlusal reduction so deep that the occlusal surface meets the shoulder; a
    /// rounding that does not fit the wall; an occlusal surface not seen from above inside the
    /// occlusal boundary; a design that opens the pulp, naming the place), Internal.
    [[nodiscard]] Result<PreparationDesign> design(const PreparationParams& params);

    /// The axis the designer works with (unit direction, occlusal).
    const Axis& axis() const;
    /// Triangles of the tooth and of its root part at margin height 0.
    std::size_t tooth_triangles() const;
    std::size_t root_triangles() const;

    PreparationDesigner(PreparationDesigner&&) noexcept;
    PreparationDesigner& operator=(PreparationDesigner&&) noexcept;
    ~PreparationDesigner();

  private:
    PreparationDesigner();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// One-off: create() then design(). Errors: as those two.
[[nodiscard]] Result<PreparationDesign> design_preparation(const PreparationInput& input,
                                                           const PreparationParams& params,
                                                           const Progress& progress = {});

}  // namespace crownprep::geo
