#pragma once
// Internal to geometry/sample: the analytic lower first molar behind the built-in sample, as
// signed implicit functions in the tooth's LOCAL frame (+z occlusal along the long axis, +x
// mesial, +y lingual, origin at the centre of the CEJ). make_molar polygonises them, make_scan
// reuses the margin height, MolarAnatomy answers enamel / CEJ queries with them.
//
// Construction (all smooth min/max of simple fields, so the zero set is one smooth closed surface):
//   crown   = smax(lateral wall ρ - R(θ, z), z - H(x, y))   R: star-shaped outline with cervical
//             constriction, heights of contour and groove notches; H: occlusal height field =
//             smooth max of five rounded cusp cones, two marginal ridges and a fossa floor, minus
//             groove and pit valleys.
//   trunk   = crown cut by the furcation plane (rounded)
//   roots   = mesial and distal tapered, curved (distally) cones with kidney-shaped sections
//   tooth   = smin(trunk, smin(mesial root, distal root))
//   pulp    = chamber + four horns + three canals (MB, ML in the mesial root, D in the distal)

#include <Eigen/Geometry>

#include <array>

#include "geometry/sample/molar.h"

namespace crownprep::geo::detail {

class ToothShape {
  public:
    explicit ToothShape(const MolarParams& params);

    /// Approximate signed distance to the outer tooth surface (mm): < 0 inside. Local frame.
    double tooth(const Eigen::Vector3d& q) const;
    /// Approximate signed distance to the pulp surface (mm): < 0 inside. Local frame.
    double pulp(const Eigen::Vector3d& q) const;

    /// Height of the CEJ above the local xy plane in the direction of q (mm).
    double cej_z(const Eigen::Vector3d& q) const;
    /// Height of the gingival margin (coronal to the CEJ, same scallop) in the direction of q.
    double margin_z(const Eigen::Vector3d& q) const;
    /// Expected enamel thickness at local point q (0 at and below the CEJ).
    double enamel_thickness(const Eigen::Vector3d& q) const;

    Eigen::AlignedBox3d tooth_box() const;  ///< contains the tooth with a margin
    Eigen::AlignedBox3d pulp_box() const;   ///< contains the pulp with a margin

    /// Nominal cusp tip (local) for MB, DB, D, ML, DL (index as in MolarParams::cusp_height_mm).
    Eigen::Vector3d cusp_tip(int i) const;
    /// Centre of the central fossa in the local xy plane.
    Eigen::Vector2d central_fossa() const { return fossa_; }
    double furcation_z() const { return z_furc_; }
    double buccal_cej_z() const { return cej_b_; }

    /// The rigid motion local → scan frame for these params (tilt mesio-lingually, then rotate).
    const Eigen::Isometry3d& local_to_scan() const { return local_to_scan_; }

    struct Root {
        double x0, y0, a0, b0, div, curv, groove, z_apex;
    };
    struct Cusp {
        Eigen::Vector2d tip;
        double z, slope, round, stretch_x;
    };

  private:
    double lateral(const Eigen::Vector3d& q) const;
    double occlusal_height(double x, double y) const;
    double root(const Root& r, const Eigen::Vector3d& q) const;
    Eigen::Vector2d root_centre(const Root& r, double t) const;
    double root_t(const Root& r, double z) const;

    MolarParams params_;
    double a_ = 5.5, b_ = 5.0;  // half crown MD / BL
    double cej_b_ = -0.55, cej_l_ = -0.45, cej_m_ = 0.7, cej_d_ = 0.55;
    double z_top_ = 6.95, z_fossa_ = 4.5, z_furc_ = -3.85, z_root_start_ = -0.25;
    double hoc_b_ = 0, hoc_l_ = 0, hoc_p_ = 0;
    std::array<Cusp, 5> cusps_{};
    Eigen::Vector2d fossa_, mesial_pit_, distal_pit_;
    std::array<Eigen::Vector2d, 4> ridge_ends_{};  // mesial ridge (0,1), distal ridge (2,3)
    double ridge_z_m_ = 0, ridge_z_d_ = 0;
    std::array<std::array<Eigen::Vector2d, 2>, 6> grooves_{};
    std::array<double, 3> lateral_groove_theta_{}, lateral_groove_z_{}, lateral_groove_depth_{};
    Root mesial_{}, distal_{};
    double chamber_z_ = 0.45;
    Eigen::Isometry3d local_to_scan_ = Eigen::Isometry3d::Identity();
};

/// The canonical cusp heights (MB, DB, D, ML, DL) above the fossa, mm.
std::array<double, 5> canonical_cusp_heights();

}  // namespace crownprep::geo::detail
