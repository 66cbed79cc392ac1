#pragma once
// The tooth's long axis: from geodesic layers (paper: "Geodesic-based extraction of long axis of
// tooth from CT reconstruction model", Fig 5) and from the inner shoulder margin of a preparation
// (paper: "Extraction of long axis of tooth from preparation model", Fig 9a).

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/geodesic/heat_geodesics.h"

namespace crownprep::geo {

/// A directed line: origin (mm) and unit direction (pointing occlusally).
struct Axis {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

struct AxisOptions {
    int layers = 10;  ///< equal intervals of the normalised geodesic distance
    /// Layers used for the line fit, as a range [first_layer, last_layer] (inclusive, 0-based, clamped);
    /// the default uses all of them (the paper's method). A variant fits only the middle layers, where
    /// the layer is a ring around the tooth rather than the occlusal cap or the root tips.
    int first_layer = 0;
    int last_layer = -1;  ///< -1 = layers - 1
    HeatOptions heat;
};

struct AxisResult {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();     ///< on the line: the mean of the fitted centres
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ(); ///< unit, towards the origin pick's side
    std::vector<Eigen::Vector3d> layer_centres;           ///< #layers (area-weighted centroid; empty layers skipped)
    std::vector<double> layer_areas_mm2;                  ///< same length as layer_centres
    double rms_mm = 0.0;                                  ///< RMS distance of the fitted centres from the line
};

/// Long axis by geodesic stratification: heat-method distance from `origin_on_crown` to every vertex,
/// normalised to [0, 1], split into `layers` equal intervals; the area-weighted centroid of each
/// layer's vertices; a least-squares 3D line through the centres (PCA); directed towards the origin.
/// Errors: InvalidInput (empty mesh, layers < 2, origin farther than 2 mm from the surface, fewer than
/// 2 non-empty layers), SolverFailed.
[[nodiscard]] Result<AxisResult> long_axis_from_geodesics(const TriMesh& tooth, const Eigen::Vector3d& origin_on_crown,
                                                          const AxisOptions& options = {});

/// The same with a precomputed heat operator (the interactive case: the user drags the origin).
[[nodiscard]] Result<AxisResult> long_axis_from_geodesics(const HeatGeodesics& heat, const MeshArrays& tooth,
                                                          const Eigen::Vector3d& origin_on_crown,
                                                          const AxisOptions& options = {});

/// Axis from a closed loop such as the inner shoulder margin of a preparation: the direction is the
/// vector area Σ ½ (p_i - c) × (p_{i+1} - c) (the integral of the normals of the triangles
/// (c, p_i, p_{i+1}), c the loop centroid), i.e. the normal of the loop's best-fit plane, through c.
/// Directed towards `occlusal_hint` (a point on the occlusal side, or a direction when
/// `hint_is_direction`); without a hint the right-hand rule of the loop order decides.
/// Errors: InvalidInput (fewer than 3 points, non-finite, zero vector area: a degenerate loop).
[[nodiscard]] Result<Axis> axis_from_shoulder_margin(const std::vector<Eigen::Vector3d>& inner_margin_loop,
                                                     const std::optional<Eigen::Vector3d>& occlusal_hint = std::nullopt,
                                                     bool hint_is_direction = false);

/// Fits a line to points by PCA (least squares, orthogonal distances): through the mean, along the
/// principal direction (sign arbitrary). Errors: InvalidInput (fewer than 2 distinct points).
[[nodiscard]] Result<Axis> fit_line(const std::vector<Eigen::Vector3d>& points,
                                    const std::vector<double>& weights = {});

}  // namespace crownprep::geo
