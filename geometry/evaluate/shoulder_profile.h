#pragma once
// The shoulder's feature points on one cross-section profile (paper Fig 9c, e, f): the outer
// margin, the inner turning point of the shoulder and the occlusal boundary feature point, found
// as intersections of lines fitted to the root, the ledge, the axial wall and the occlusal surface.
// Fitted lines rather than sharp vertices, so that a rounded shoulder, a chamfer, a rounded
// internal line angle or a noisy scan still give the virtual sharp corner the design refers to.

#include <vector>

#include "geometry/evaluate/evaluation.h"

namespace crownprep::geo {

struct ProfileOptions {
    double sample_step_mm = 0.01;     ///< the profile is resampled uniformly by arc length
    double tangent_window_mm = 0.05;  ///< half-length of the chord that gives a sample's direction
    /// A sample whose direction is within this angle of the inward horizontal belongs to a
    /// horizontal run (ledge, occlusal surface), else to a vertical one (root, axial wall). Halfway
    /// between a flat shoulder (0°) and a wall of up to 30° taper.
    double horizontal_limit_rad = 1.0471975511965976;  // 60°
    double min_run_mm = 0.2;          ///< a wall or occlusal run is at least this long
    double root_window_mm = 1.0;      ///< root samples used below the departure point
    double occlusal_window_mm = 1.0;  ///< occlusal samples used after the wall's top
    /// Samples within max(this, 3 σ) of a fitted line extend it, σ the larger of the fit's RMS and
    /// noise_sigma_mm.
    double fit_tolerance_mm = 0.003;
    /// The surface noise level (the evaluator sets it to a fifth of the unchanged tolerance).
    double noise_sigma_mm = 0.0;
    /// Runs of outliers up to this long do not stop a fit from growing (noise is correlated over
    /// about a mesh edge).
    double fit_gap_mm = 0.15;
    double min_ledge_mm = 0.05;  ///< a shorter ledge run is not fitted (horizontal fallback)
    /// The outer margin (the ledge line's crossing with the original profile, else with the root
    /// line) lies at most this far from where the profile leaves the original surface.
    double max_margin_offset_mm = 0.3;
};

/// Finds the features of `section.profile` (already filled, root first, in the section's 2D
/// frame; `section.original_profile` too, when known, for the outer margin) and fills every
/// feature field of `section` (lines, points, width, angles, undercut,
/// valid, note). `distance_mm[i]` is the distance of profile point i to the original surface;
/// points within `unchanged_tolerance_mm` are the untouched root.
/// Never fails: a profile without a recognisable shoulder leaves `valid` false with a note.
void measure_shoulder_profile(ShoulderSection& section, const std::vector<double>& distance_mm,
                              double unchanged_tolerance_mm, const ProfileOptions& options = {});

/// Total-least-squares line through points (PCA); rms in Line2. Fewer than 2 points: a line
/// through the first one (or the origin) along +u with rms 0.
Line2 fit_line_2d(const std::vector<Eigen::Vector2d>& points);

/// The intersection of two lines, or false when they are within `min_angle_rad` of parallel.
bool intersect_lines(const Line2& a, const Line2& b, double min_angle_rad, Eigen::Vector2d& out);

}  // namespace crownprep::geo
