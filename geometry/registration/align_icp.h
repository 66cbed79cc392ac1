#pragma once
// Iterative closest point refinement of a rigid registration (stage 5; paper: "the iterative
// closest point (ICP) on the registered data to achieve precise matching"). Besl & McKay 1992
// (point-to-point), Chen & Medioni 1992 (point-to-plane), Chetverikov et al. 2002 (trimming).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

enum class IcpMetric {
    PointToPlane,  ///< minimise the distance along the fixed surface's normal (fast, exact on
                   ///< smooth surfaces)
    PointToPoint,  ///< minimise the Euclidean pair distance (closed-form Kabsch step)
};

struct IcpOptions {
    IcpMetric metric = IcpMetric::PointToPlane;
    /// Pair with the exact closest point on the fixed triangles (TriangleBvh) and its face normal
    /// instead of the nearest fixed vertex and its vertex normal. Slower; better when the two
    /// meshes are sampled differently (CT vs scan).
    bool exact_closest_point = false;
    int max_iterations = 50;
    /// Pairs farther apart than this are rejected (mm).
    double max_pair_distance_mm = 2.5;
    /// Adaptive rejection: pairs farther than this many RMS of the surviving pair distances are
    /// rejected (3 ≈ 3σ). 0 switches it off.
    double adaptive_sigma = 3.0;
    /// Pairs whose normals (moving normal after the current transform vs fixed normal) differ by
    /// more than this are rejected (radians). >= pi switches it off; so do missing moving normals.
    /// When most first-iteration pairs disagree by ~pi the meshes are oppositely oriented and the
    /// test is applied to the flipped normals.
    double max_normal_angle_rad = 1.0471975511965976;  // 60 degrees
    /// Keep only this fraction of the surviving pairs, the closest ones (trimmed ICP): set it to
    /// about the expected overlap, e.g. 0.5 when the fixed surface covers half of the moving one.
    double trim_fraction = 1.0;
    /// Reject pairs whose fixed point is on the fixed surface's open boundary (a boundary vertex,
    /// or a triangle touching one): closest points pile up there when the fixed surface covers
    /// only part of the moving one (Turk & Levoy 1994). Needs a target built from a mesh.
    bool reject_boundary = true;
    /// Point-to-plane only: also estimate one offset d of the fixed surface along its own normals
    /// (IcpResult::normal_offset_mm), i.e. fit n·(T·p - q) = d instead of 0. For a fixed surface
    /// that is uniformly too thin or too fat, such as a CT iso-surface whose threshold is not at
    /// the partial-volume midpoint (the sample's 1200 HU surface lies ~0.07 mm inside the tooth):
    /// without it, a partial moving surface (a crown cap) shifts along its axis to split the
    /// difference. Needs pairs facing in many directions (a cap does); on a plane d and the
    /// translation along the normal cannot be told apart.
    bool estimate_normal_offset = false;
    /// Use every `sample_stride`-th moving vertex (deterministic subsampling).
    int sample_stride = 1;
    /// Converged when one step rotates less than this (radians) and translates less than
    /// `tolerance_translation_mm`, or when the RMS changes by less than `tolerance_relative_rms`
    /// (relative) with the same number of pairs.
    double tolerance_rotation_rad = 1e-7;
    double tolerance_translation_mm = 1e-6;
    double tolerance_relative_rms = 1e-7;
    /// Keep the transform after every iteration in IcpResult::history (for animating the GUI).
    bool record_history = true;
    /// Worker threads for the correspondence search (0: all hardware threads). The result does
    /// not depend on it.
    int threads = 0;
    /// Called after every iteration with (iteration from 1, current moving→fixed transform, RMS of
    /// that iteration's pairs in mm). From the calling thread.
    std::function<void(int, const Eigen::Isometry3d&, double)> on_iteration;
};

struct IcpResult {
    Eigen::Isometry3d moving_to_fixed =
        Eigen::Isometry3d::Identity();  ///< maps moving into fixed, mm
    double rms_mm = 0.0;      ///< RMS pair distance at the start of the last iteration, mm
    int iterations = 0;       ///< steps taken
    double overlap = 0.0;     ///< accepted pairs / sampled moving points, at the last iteration
    std::size_t pairs = 0;    ///< accepted pairs at the last iteration
    std::size_t samples = 0;  ///< moving points used
    bool converged = false;   ///< false: stopped at max_iterations
    /// With IcpOptions::estimate_normal_offset: the fixed surface's offset along its normals that
    /// best explains the pairs (mm; > 0: the moving points lie outside it); otherwise 0.
    double normal_offset_mm = 0.0;
    std::vector<Eigen::Isometry3d> history;  ///< initial, then after each iteration (if recorded)
};

/// Precomputed fixed side of ICP (kd-tree over the fixed vertices, their normals, and a BVH when
/// exact closest points are asked for): build once, align many moving shapes or restart often.
class IcpTarget {
  public:
    /// From a mesh: vertices + area-weighted vertex normals (+ a BVH if `exact_closest_point`).
    /// Errors: InvalidInput (no vertices, non-finite coordinates).
    [[nodiscard]] static Result<IcpTarget> create(const TriMesh& fixed,
                                                  bool exact_closest_point = false);
    /// From a point cloud: #P points (mm) and #P unit normals (normals may be empty only for
    /// point-to-point). Errors: InvalidInput (empty, size mismatch, non-finite).
    [[nodiscard]] static Result<IcpTarget> create(std::vector<Eigen::Vector3d> points,
                                                  std::vector<Eigen::Vector3d> normals);

    /// Aligns #M moving points (mm) with optional #M unit normals (empty: no normal test),
    /// starting from `initial` (moving → fixed).
    /// Errors: InvalidInput (empty, size mismatch, non-finite, point-to-plane without fixed
    /// normals, exact_closest_point without a mesh target, bad options), SolverFailed (fewer than
    /// 6 pairs survive rejection: start closer, raise max_pair_distance_mm), Cancelled.
    [[nodiscard]] Result<IcpResult> align(const std::vector<Eigen::Vector3d>& moving_points,
                                          const std::vector<Eigen::Vector3d>& moving_normals,
                                          const Eigen::Isometry3d& initial,
                                          const IcpOptions& options = {},
                                          const Progress& progress = {}) const;

    IcpTarget(IcpTarget&&) noexcept;
    IcpTarget& operator=(IcpTarget&&) noexcept;
    ~IcpTarget();

  private:
    IcpTarget();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// One-off ICP: rigid motion mapping `moving` (e.g. the CT tooth) onto `fixed` (e.g. the scan
/// crown), refined from `initial` (usually align_landmarks' result). Deterministic.
/// \param moving #V vertices used (every sample_stride-th) with area-weighted normals, mm
/// \param fixed  the surface to match, mm
/// Errors: as IcpTarget::create and IcpTarget::align.
[[nodiscard]] Result<IcpResult> align_icp(const TriMesh& moving, const TriMesh& fixed,
                                          const Eigen::Isometry3d& initial,
                                          const IcpOptions& options = {},
                                          const Progress& progress = {});

}  // namespace crownprep::geo
