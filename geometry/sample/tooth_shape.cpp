#include "geometry/sample/tooth_shape.h"
#include "geometry/sample/smooth_blend.h"

#include <algorithm>
#include <cmath>

namespace crownprep::geo::detail {
namespace {


inline double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

inline double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                               const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - a - t * ab).norm();
}

inline double angle_diff(double a, double b) {
    double d = std::fmod(a - b, 2.0 * M_PI);
    if (d > M_PI) d -= 2.0 * M_PI;
    if (d < -M_PI) d += 2.0 * M_PI;
    return d;
}

// Rounded cone: value z at the tip, falling with `slope` away from it, tip rounded over `round`.
inline double rounded_cone(double d, double z, double slope, double round) {
    return z - slope * (std::sqrt(d * d + round * round) - round);
}

}  // namespace

std::array<double, 5> canonical_cusp_heights() {
    return {2.0, 1.85, 1.35, 2.45, 2.3};
}

ToothShape::ToothShape(const MolarParams& params) : params_(params) {
    const double md = params.mesiodistal_mm, bl = params.buccolingual_mm;
    const double ch = params.crown_height_mm, rl = params.root_length_mm;
    std::array<double, 5> h = params.cusp_height_mm;
    if (std::all_of(h.begin(), h.end(), [](double v) { return v == 0.0; }))
        h = canonical_cusp_heights();
    a_ = 0.5 * md;
    b_ = 0.5 * bl;
    z_top_ = cej_b_ + ch;
    const double hmax = *std::max_element(h.begin(), h.end());
    z_fossa_ = z_top_ - hmax;
    // Heights of contour: buccal in the cervical third, lingual in the middle third, the
    // proximal contacts at the junction of the middle and occlusal thirds.
    hoc_b_ = cej_b_ + 0.22 * ch;
    hoc_l_ = cej_b_ + 0.45 * ch;
    hoc_p_ = cej_b_ + 0.68 * ch;
    z_furc_ = cej_b_ - 3.3;
    z_root_start_ = cej_b_ + 0.3;

    // Cusps (MB, DB, D, ML, DL): tips as fractions of the half crown, lingual cusps taller and
    // more pointed (smaller rounding), buccal cusps lower and rounder, D small on the DB corner.
    const std::array<Eigen::Vector2d, 5> tips = {
        Eigen::Vector2d(0.48 * a_, -0.50 * b_), Eigen::Vector2d(-0.10 * a_, -0.56 * b_),
        Eigen::Vector2d(-0.66 * a_, -0.36 * b_), Eigen::Vector2d(0.47 * a_, 0.50 * b_),
        Eigen::Vector2d(-0.34 * a_, 0.52 * b_)};
    const std::array<double, 5> round = {1.3, 1.25, 1.0, 0.75, 0.8};
    const std::array<double, 5> stretch = {1.15, 1.1, 1.0, 1.15, 1.1};
    fossa_ = Eigen::Vector2d(-0.05 * a_, 0.05 * b_);
    mesial_pit_ = Eigen::Vector2d(0.58 * a_, 0.02 * b_);
    distal_pit_ = Eigen::Vector2d(-0.54 * a_, 0.06 * b_);
    for (int i = 0; i < 5; ++i) {
        Cusp& c = cusps_[i];
        c.tip = tips[i];
        c.z = z_fossa_ + h[i];
        c.round = round[i];
        c.stretch_x = stretch[i];
        // Slope chosen so that every cusp cone reaches the fossa floor at its pit: the cones
        // then meet along V-shaped valleys, which are the developmental grooves.
        const Eigen::Vector2d target = (i == 2) ? distal_pit_ : fossa_;
        const double target_z = (i == 2) ? z_fossa_ + 0.25 : z_fossa_;
        const Eigen::Vector2d d = target - c.tip;
        const double dist = std::hypot(d.x() / c.stretch_x, d.y());
        c.slope = (c.z - target_z) / (std::sqrt(dist * dist + c.round * c.round) - c.round);
    }
    ridge_ends_ = {Eigen::Vector2d(0.80 * a_, -0.36 * b_), Eigen::Vector2d(0.78 * a_, 0.36 * b_),
                   Eigen::Vector2d(-0.80 * a_, -0.14 * b_), Eigen::Vector2d(-0.64 * a_, 0.42 * b_)};
    ridge_z_m_ = z_fossa_ + 0.52 * (h[0] + h[3]) * 0.5;
    ridge_z_d_ = z_fossa_ + 0.55 * (h[2] + h[4]) * 0.5;
    const Eigen::Vector2d buccal_end(0.5 * (tips[0].x() + tips[1].x()), -0.82 * b_);
    const Eigen::Vector2d db_start(-0.36 * a_, 0.02 * b_);
    const Eigen::Vector2d db_end(0.5 * (tips[1].x() + tips[2].x()) - 0.1 * a_, -0.84 * b_);
    const Eigen::Vector2d lingual_end(0.5 * (tips[3].x() + tips[4].x()), 0.84 * b_);
    grooves_ = {{{mesial_pit_, fossa_},
                 {fossa_, distal_pit_},
                 {fossa_, buccal_end},
                 {db_start, db_end},
                 {fossa_, lingual_end},
                 {distal_pit_, distal_pit_ + Eigen::Vector2d(-0.02, 0.01)}}};
    // Notches of the grooves on the buccal / lingual faces (buccal, distobuccal, lingual).
    lateral_groove_theta_ = {std::atan2(-b_, buccal_end.x()), std::atan2(db_end.y(), db_end.x()),
                             std::atan2(b_, lingual_end.x())};
    lateral_groove_z_ = {cej_b_ + 0.45 * ch, cej_b_ + 0.6 * ch, cej_b_ + 0.55 * ch};
    lateral_groove_depth_ = {0.30, 0.22, 0.26};

    // Roots: mesial broad BL with a developmental depression (kidney section), curving
    // distally; distal a little shorter and rounder. Apex of the mesial root at -root_length.
    mesial_ = {0.20 * md, 0.0, 0.175 * md, 0.40 * bl, 0.35, -1.15, 0.22, -rl};
    distal_ = {-0.20 * md, 0.0, 0.17 * md, 0.37 * bl, -0.55, -0.45, 0.12, -rl + 0.8};
    chamber_z_ = cej_b_ + 1.0;

    // Rigid placement: tilt the long axis towards mesio-lingual, then rotate about +z.
    const Eigen::Vector3d tilt_axis = Eigen::Vector3d(-0.447, 0.894, 0.0).normalized();
    local_to_scan_ = Eigen::Isometry3d::Identity();
    local_to_scan_.linear() =
        (Eigen::AngleAxisd(params.crown_rotation_rad, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(params.crown_tilt_rad, tilt_axis))
            .toRotationMatrix();
}

double ToothShape::cej_z(const Eigen::Vector3d& q) const {
    const double r = std::hypot(q.x(), q.y());
    const double c = r > 1e-12 ? q.x() / r : 1.0;
    const double s = r > 1e-12 ? q.y() / r : 0.0;
    const double base = s < 0 ? cej_b_ : cej_l_;
    const double prox = c > 0 ? cej_m_ : cej_d_;
    return base + (prox - base) * std::pow(std::abs(c), 1.5);
}

double ToothShape::margin_z(const Eigen::Vector3d& q) const {
    const double r = std::hypot(q.x(), q.y());
    const double c = r > 1e-12 ? q.x() / r : 1.0;
    return cej_z(q) + 0.6 + 0.3 * c * c;
}

double ToothShape::enamel_thickness(const Eigen::Vector3d& q) const {
    const double zc = cej_z(q);
    if (q.z() <= zc) return 0.0;
    const double u = std::clamp((q.z() - zc) / (z_fossa_ + 0.5 - zc), 0.0, 1.0);
    return params_.enamel_thickness_mm * u * (2.0 - u);
}

double ToothShape::lateral(const Eigen::Vector3d& q) const {
    const double x = q.x(), y = q.y(), z = q.z();
    const double rho = std::hypot(x, y);
    const double c = rho > 1e-9 ? x / rho : 1.0;
    const double s = rho > 1e-9 ? y / rho : 0.0;
    // Outline: a superellipse per quadrant (buccal boxier, lingual converging).
    const double n = s < 0 ? (c > 0 ? 2.9 : 2.6) : (c > 0 ? 2.5 : 2.25);
    const double sum = std::pow(std::abs(c) / a_, n) + std::pow(std::abs(s) / b_, n);
    double r = std::pow(sum, -1.0 / n);
    // Cervical constriction and heights of contour.
    const double c2 = c * c, s2 = s * s;
    const double zh = hoc_p_ * c2 + (s < 0 ? hoc_b_ : hoc_l_) * s2;
    const double cc = 0.80 * c2 + (s < 0 ? 0.82 : 0.86) * s2;
    const double zc = cej_z(q);
    double p;
    if (z >= zh) {
        p = 1.0 - 0.010 * (z - zh) * (z - zh);
    } else if (z >= zc) {
        const double t = (zh - z) / (zh - zc);
        p = 1.0 - (1.0 - cc) * t * t;
    } else {
        const double u = zc - z;
        const double d_above = 2.0 * (1.0 - cc) / (zh - zc);
        const double d0 = std::max(d_above - 0.025, 0.0);
        p = cc - 0.025 * u - d0 * 0.6 * (1.0 - std::exp(-u / 0.6));
    }
    r *= p;
    // Groove notches on the buccal and lingual faces (they fade out towards the cervix), and
    // the lobes of the five cusps bulging the outline between them.
    if (rho > 1e-9) {
        const double theta = std::atan2(y, x);
        const double lobe_fade = smoothstep(zc, zc + 1.5, z);
        for (const Cusp& cusp : cusps_) {
            const double d = angle_diff(theta, std::atan2(cusp.tip.y(), cusp.tip.x())) / 0.4;
            r += 0.07 * std::exp(-d * d) * lobe_fade;
        }
        for (int g = 0; g < 3; ++g) {
            const double w = 0.55 / r;
            const double d = angle_diff(theta, lateral_groove_theta_[g]) / w;
            if (std::abs(d) > 4.0) continue;
            r -= lateral_groove_depth_[g] * std::exp(-d * d) *
                 smoothstep(lateral_groove_z_[g], lateral_groove_z_[g] + 1.2, z);
        }
    }
    // Furcation concavities on the buccal and lingual faces of the root trunk.
    if (z < zc) {
        const double f = smoothstep(0.0, zc - z_furc_, zc - z);
        r -= 0.55 * f * s2 * std::exp(-(x / 1.3) * (x / 1.3));
    }
    return rho - r;
}

double ToothShape::occlusal_height(double x, double y) const {
    const Eigen::Vector2d p(x, y);
    double hgt = z_fossa_ - 0.6;  // floor
    for (const Cusp& c : cusps_) {
        const double d = std::hypot((x - c.tip.x()) / c.stretch_x, y - c.tip.y());
        hgt = smax(hgt, rounded_cone(d, c.z, c.slope, c.round), 0.3);
    }
    hgt = smax(
        hgt,
        rounded_cone(segment_distance(p, ridge_ends_[0], ridge_ends_[1]), ridge_z_m_, 0.9, 0.6),
        0.35);
    hgt = smax(
        hgt,
        rounded_cone(segment_distance(p, ridge_ends_[2], ridge_ends_[3]), ridge_z_d_, 0.9, 0.6),
        0.35);
    // Grooves (fissures) and pits: the deepest valley term wins, so crossings don't over-deepen.
    double cut = 0.0;
    for (int g = 0; g < 5; ++g) {
        const double d = segment_distance(p, grooves_[g][0], grooves_[g][1]) / 0.30;
        cut = std::max(cut, 0.24 * std::exp(-d * d));
    }
    const double df = (p - fossa_).squaredNorm(), dm = (p - mesial_pit_).squaredNorm(),
                 dd = (p - distal_pit_).squaredNorm();
    cut = std::max({cut, 0.40 * std::exp(-df / 0.20), 0.32 * std::exp(-dm / 0.12),
                    0.32 * std::exp(-dd / 0.12)});
    return hgt - cut;
}

double ToothShape::root_t(const Root& r, double z) const {
    return std::clamp((z_root_start_ - z) / (z_root_start_ - r.z_apex), 0.0, 1.0);
}

Eigen::Vector2d ToothShape::root_centre(const Root& r, double t) const {
    return {r.x0 + r.div * t + r.curv * t * t, r.y0 + 0.15 * t};
}

double ToothShape::root(const Root& r, const Eigen::Vector3d& q) const {
    const double t = root_t(r, q.z());
    const Eigen::Vector2d c = root_centre(r, t);
    const double a = r.a0 * (1.0 - 0.62 * std::pow(t, 1.2));
    const double b = r.b0 * (1.0 - 0.72 * std::pow(t, 1.1));
    const double dx = q.x() - c.x(), dy = q.y() - c.y();
    const double aa = a * (1.0 - r.groove * std::exp(-(dy / (0.5 * b)) * (dy / (0.5 * b))));
    const double e = (std::hypot(dx / aa, dy / b) - 1.0) * std::min(aa, b);
    double f = smax(e, r.z_apex - q.z(), 0.7);
    f = smax(f, q.z() - z_root_start_, 0.4);
    return f;
}

double ToothShape::tooth(const Eigen::Vector3d& q) const {
    const double crown = smax(lateral(q), q.z() - occlusal_height(q.x(), q.y()), 0.6);
    const double trunk = smax(crown, z_furc_ - q.z(), 1.0);
    const double roots = smin(root(mesial_, q), root(distal_, q), 0.35);
    return smin(trunk, roots, 0.9);
}

double ToothShape::pulp(const Eigen::Vector3d& q) const {
    const Eigen::Vector3d axes(0.22 * 2 * a_, 0.19 * 2 * b_, 0.75);
    const Eigen::Vector3d d(q.x() / axes.x(), q.y() / axes.y(), (q.z() - chamber_z_) / axes.z());
    double chamber = (d.norm() - 1.0) * axes.z();
    for (int i : {0, 1, 3, 4}) {
        const Eigen::Vector3d horn(0.5 * cusps_[i].tip.x(), 0.5 * cusps_[i].tip.y(),
                                   chamber_z_ + (i >= 3 ? 1.45 : 1.3));
        chamber = smin(chamber, (q - horn).norm() - 0.5, 0.45);
    }
    double canals = 1e9;
    const double t_end = 0.72;
    auto canal = [&](const Root& r, double y_offset) {
        const double t = root_t(r, q.z());
        // Canals leave the chamber floor towards the middle of the tooth and reach the
        // root centre line apically (keeps >= 1.5 mm of dentin at the cervix).
        const double inward = -std::copysign(0.45 * (1.0 - t) * (1.0 - t), r.x0);
        const Eigen::Vector2d c =
            root_centre(r, t) + Eigen::Vector2d(inward, y_offset * (1.0 - 0.6 * t));
        const double rad = 0.36 - 0.22 * t;
        double f = std::hypot(q.x() - c.x(), q.y() - c.y()) - rad;
        const double z_end = z_root_start_ - t_end * (z_root_start_ - r.z_apex);
        f = smax(f, z_end - q.z(), 0.2);
        f = smax(f, q.z() - chamber_z_, 0.3);
        return f;
    };
    canals = std::min(canals, canal(mesial_, -0.33 * mesial_.b0));
    canals = std::min(canals, canal(mesial_, 0.33 * mesial_.b0));
    canals = std::min(canals, canal(distal_, 0.0));
    return smin(chamber, canals, 0.5);
}

Eigen::AlignedBox3d ToothShape::tooth_box() const {
    const double m = 0.7;
    return {Eigen::Vector3d(-a_ - m, -b_ - m, mesial_.z_apex - m),
            Eigen::Vector3d(a_ + m, b_ + m, z_top_ + m)};
}

Eigen::AlignedBox3d ToothShape::pulp_box() const {
    const double m = 0.5;
    return {Eigen::Vector3d(-0.5 * a_ - 1.5 - m, -0.5 * b_ - 1.5 - m, mesial_.z_apex),
            Eigen::Vector3d(0.5 * a_ + 1.5 + m, 0.5 * b_ + 1.5 + m, chamber_z_ + 2.5)};
}

Eigen::Vector3d ToothShape::cusp_tip(int i) const {
    return {cusps_[i].tip.x(), cusps_[i].tip.y(), cusps_[i].z};
}

}  // namespace crownprep::geo::detail
