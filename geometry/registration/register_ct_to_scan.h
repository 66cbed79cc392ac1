#pragma once
// The whole CT→scan registration the app runs (stage 5): the CT tooth (closed, CT frame, with its
// roots) onto the WHOLE dental scan (crown, gingiva, neighbours), from picked point pairs or from
// none. Independent of the margin cut: the scan is cropped here, around the current placement of
// the CT tooth, with a crop that shrinks as the placement improves.
//
// Paper: "four corresponding non-collinear points ... alignment of feature points, then the
// iterative closest point (ICP) on the registered data". Beyond it: sloppy picks are fine (the
// landmarks only start ICP), and an automatic global search replaces the picks.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/registration/align_landmarks.h"

namespace crownprep::geo {

/// The fine registration: crop + ICP rounds from an initial placement.
struct CtScanRefineOptions {
    /// Crop radii, one ICP round each (mm): round k keeps the scan vertices within crop_radii_mm[k]
    /// of the CT tooth as currently placed, whose normals agree with the tooth's there. The first
    /// must exceed the initial error (picks 1.5 mm off leave ~1-2 mm); the last, the residual
    /// (scanner noise, CT surface error) plus a margin.
    std::vector<double> crop_radii_mm = {3.0, 1.5, 0.6, 0.3, 0.15};
    /// Scan normals farther than this from the CT tooth's normal at the nearest point are not
    /// cropped (radians): the gingiva leaves the tooth at an angle along the margin.
    double max_normal_angle_rad = 0.7853981633974483;  // 45 degrees
    int max_iterations_per_round = 60;
    /// Estimate one offset of the CT surface along its normals
    /// (IcpOptions::estimate_normal_offset): a CT iso-surface lies a few hundredths of a mm inside
    /// or outside the true tooth.
    bool estimate_normal_offset = true;
    /// Fewer cropped scan vertices than this is an error (the placement is far off).
    std::size_t min_crop_vertices = 200;
    int threads = 0;  ///< ICP correspondence threads (0: all)
    /// Keep the CT→scan placement after every ICP step in CtScanRegistration::history (a few
    /// hundred 4x4 matrices: cheap), for an animated replay in the window.
    bool record_history = true;
    /// ICP points per round (the cropped scan subsampled evenly; 0: all): early rounds only bring
    /// the placement closer, the last one sets the accuracy.
    std::size_t round_points = 4000;
    std::size_t final_round_points = 15000;
    /// from_picks: also try the landmark placement rotated by 15 and 30 degrees about six
    /// directions (a coarse ICP each), keeping the best: picks 1.5 mm off can leave 30 degrees.
    bool pick_starts = true;
};

/// The search without picks.
struct CtScanAutoOptions {
    /// Starts from the tip patterns: one CT crown tip on one scan tip at one of 36 rotations about
    /// the scan's occlusal direction; a start scores the number of CT tips that land within
    /// tip_match_mm of a scan tip. The best `max_starts` distinct ones (> 15 deg or > 2 mm apart)
    /// get a coarse ICP.
    int max_starts = 24;
    double tip_match_mm = 1.2;
    /// CT crown points used by the coarse ICP of each start.
    int coarse_samples = 1500;
    int coarse_iterations = 30;
    /// A result is confident when its coarse score beats the best start in any other basin
    /// (> 20 deg or > 2 mm away after its ICP) by this factor and the final inlier fraction
    /// exceeds min_inliers.
    double min_score_ratio = 1.15;
    double min_inliers = 0.5;
};

/// One crop + ICP round, for the log and the GUI.
struct CtScanRound {
    double crop_radius_mm = 0.0;
    std::size_t cropped_vertices = 0;
    int iterations = 0;
    double rms_mm = 0.0;
    std::size_t pairs = 0;
};

/// How the search without picks went.
struct CtScanAutoReport {
    int candidates = 0;            ///< (position, orientation) starts tried
    double best_score = 0.0;       ///< coarse score of the winner: fraction of CT crown samples
                                   ///< within 0.2 mm of the scan after its coarse ICP
    double runner_up_score = 0.0;  ///< the best start in another orientation basin (> 20 deg)
    double inliers = 0.0;          ///< after the fine registration: fraction of the CT crown
                                   ///< samples within 0.05 mm of the scan
    bool confident = false;        ///< see CtScanAutoOptions; false: ask the user for picks
    Eigen::Vector3d scan_occlusal = Eigen::Vector3d::UnitZ();  ///< the scan's occlusal direction
    Eigen::Vector3d ct_axis = Eigen::Vector3d::UnitZ();  ///< the CT tooth's axis, towards the crown
};

struct CtScanRegistration {
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();  ///< p_scan = T · p_ct, mm
    Eigen::Isometry3d initial = Eigen::Isometry3d::Identity();     ///< from the picks or the search
    double rms_mm = 0.0;               ///< RMS point-to-plane pair distance of the last round
    double overlap = 0.0;              ///< accepted pairs / cropped scan vertices, last round
    double normal_offset_mm = 0.0;     ///< the CT surface's estimated offset (> 0: scan outside)
    int iterations = 0;                ///< ICP steps over all rounds
    bool converged = false;            ///< the last round converged
    std::size_t cropped_vertices = 0;  ///< scan vertices used in the last round
    /// 0..1, how much to trust the result: the last round's overlap times
    /// max(0, 1 - rms_mm / 0.1 mm); for the automatic search, also 0 unless search.confident.
    /// Below kLowRegistrationScore show the result as a guess to check.
    double score = 0.0;
    std::vector<CtScanRound> rounds;
    /// The CT→scan placement at the start, then after every ICP step of every round (with
    /// CtScanRefineOptions::record_history): replay it to animate the registration. From picks
    /// it starts at the landmark placement, then the best coarse start, then the ICP steps.
    std::vector<Eigen::Isometry3d> history;
    LandmarkReport landmarks;           ///< from_picks only
    CtScanAutoReport search;            ///< automatic only
    std::vector<std::string> warnings;  ///< inconsistent picks, an unsure search, no convergence
};

/// Score below which a registration should be checked by the user (or redone from picks).
inline constexpr double kLowRegistrationScore = 0.5;

/// Precomputed CT tooth (BVH, normals) and scan (vertex normals, kd-tree): build once, register
/// many times (the user re-picks, drags, or asks for the automatic placement).
class CtToScanRegistrar {
  public:
    /// \param ct_tooth the closed CT tooth in the CT frame, mm (moving)
    /// \param scan     the whole dental scan in the scan frame, mm (fixed)
    /// Errors: InvalidInput (a mesh without faces, non-finite vertices).
    [[nodiscard]] static Result<CtToScanRegistrar> create(const TriMesh& ct_tooth,
                                                          const TriMesh& scan);

    /// Fine registration from an initial CT→scan placement good to ~1.5 mm and a few degrees.
    /// Errors: InvalidInput (bad options, non-finite initial), NotFound (the crop holds fewer
    /// than min_crop_vertices: the placement is too far off), SolverFailed, Cancelled.
    [[nodiscard]] Result<CtScanRegistration> refine(const Eigen::Isometry3d& initial,
                                                    const CtScanRefineOptions& options = {},
                                                    const Progress& progress = {}) const;

    /// Landmarks (align_landmarks, tolerant: inconsistent picks are warnings), a coarse ICP of
    /// the CT crown onto the scan from the landmark placement and 12 rotations of it (see
    /// CtScanRefineOptions::pick_starts), the best of them by crown samples on the scan, then
    /// refine. CtScanRegistration::initial is the landmark placement.
    /// \param ct_picks #N >= 3 points on the CT tooth (CT frame), mm
    /// \param scan_picks the #N corresponding points on the scan, mm
    /// Errors: InvalidInput (degenerate picks, as align_landmarks), as refine.
    [[nodiscard]] Result<CtScanRegistration> from_picks(
        const std::vector<Eigen::Vector3d>& ct_picks,
        const std::vector<Eigen::Vector3d>& scan_picks, const CtScanRefineOptions& options = {},
        const Progress& progress = {}) const;

    /// No picks: the scan's occlusal direction (estimate_occlusal_direction) and the CT tooth's
    /// principal axis (crown end = the wider end) fix the tilt; the cusp tips of the CT crown and
    /// of the scan (find_cusp_tips) give the starts: rotations about the occlusal direction and
    /// shifts that land many CT tips on scan tips; each of the best starts gets a coarse trimmed
    /// ICP of the CT crown onto the scan; the one with the largest fraction of crown samples on
    /// the scan is refined as above. Says when it is not sure (CtScanAutoReport::confident, and a
    /// warning): then ask the user for picks.
    /// Errors: NotFound (no occlusal direction for the scan, no cusp tips, or every start
    /// failed), InvalidInput (bad options), as refine.
    [[nodiscard]] Result<CtScanRegistration> automatic(const CtScanAutoOptions& search = {},
                                                       const CtScanRefineOptions& options = {},
                                                       const Progress& progress = {}) const;

    CtToScanRegistrar(CtToScanRegistrar&&) noexcept;
    CtToScanRegistrar& operator=(CtToScanRegistrar&&) noexcept;
    ~CtToScanRegistrar();

  private:
    CtToScanRegistrar();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// One-off: landmarks then crop + ICP. Errors: as CtToScanRegistrar::create and from_picks.
[[nodiscard]] Result<CtScanRegistration> register_ct_to_scan(
    const TriMesh& ct_tooth, const TriMesh& scan, const std::vector<Eigen::Vector3d>& ct_picks,
    const std::vector<Eigen::Vector3d>& scan_picks, const CtScanRefineOptions& options = {},
    const Progress& progress = {});

/// One-off: the search without picks, then crop + ICP. Errors: as create and automatic.
[[nodiscard]] Result<CtScanRegistration> register_ct_to_scan_auto(
    const TriMesh& ct_tooth, const TriMesh& scan, const CtScanAutoOptions& search = {},
    const CtScanRefineOptions& options = {}, const Progress& progress = {});

}  // namespace crownprep::geo
