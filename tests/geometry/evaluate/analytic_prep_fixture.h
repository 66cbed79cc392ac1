#pragma once
// Analytic full-crown preparations with known parameters, for the evaluator's and the study's
// tests and the evaluation benchmark. Header-only (the test and benchmark globs pick up only
// *_test.cpp / *_bench.cpp).
//
// The "tooth" (local frame, mm, +z occlusal): a vertical generalized cylinder over a convex
// outline (circle, ellipse or rounded rectangle), flat at the bottom, capped by the dome
// z = side_top + f(x, y), f = H (1 − (x² + y²) / R²). Its preparation keeps the side up to the
// margin (height margin_z, optionally scalloped), then, in every plane spanned by the outline
// normal N and +z (perpendicular to the outline):
//   a horizontal ledge of width w inward from the margin,
//   an optional fillet of radius r rounding the internal line angle,
//   a straight axial wall leaning inward at half the convergence angle,
//   up to the occlusal surface z = side_top + f(x, y) − d (the original's dome shifted by d along
//   the axis).
// So the true shoulder width is w, each wall angle is α/2, the convergence α, and the occlusal
// reduction along the axis d, everywhere. Both meshes are closed, built from rings of `columns`
// vertices that share their vertices row to row.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/core/primitives.h"

namespace crownprep::fixtures {

struct PrepOutline {
    enum class Shape { Circle, Ellipse, RoundedRectangle };
    Shape shape = Shape::Circle;
    double a = 5.0;              ///< radius, or half-extent along x
    double b = 5.0;              ///< half-extent along y (ellipse, rectangle)
    double corner_radius = 2.5;  ///< rounded rectangle only

    double perimeter() const {
        const double rc = corner_radius;
        return 4.0 * (a - rc) + 4.0 * (b - rc) + 2.0 * std::numbers::pi * rc;
    }
    /// Point and outward unit normal at t in [0, 1), counter-clockwise seen from +z.
    void at(double t, Eigen::Vector2d& p, Eigen::Vector2d& n) const {
        const double tau = 2.0 * std::numbers::pi;
        if (shape == Shape::Circle) {
            n = {std::cos(tau * t), std::sin(tau * t)};
            p = a * n;
            return;
        }
        if (shape == Shape::Ellipse) {
            const double phi = tau * t;
            p = {a * std::cos(phi), b * std::sin(phi)};
            n = Eigen::Vector2d(b * std::cos(phi), a * std::sin(phi)).normalized();
            return;
        }
        // Rounded rectangle by arc length from (a, 0), counter-clockwise.
        const double rc = corner_radius, hx = a - rc, hy = b - rc;
        double s = t * perimeter();
        const double straight[4] = {2 * hy, 2 * hx, 2 * hy, 2 * hx};
        const Eigen::Vector2d centres[4] = {{hx, hy}, {-hx, hy}, {-hx, -hy}, {hx, -hy}};
        // Start at the middle of the right side.
        s += hy;
        for (int k = 0;; k = (k + 1) % 4) {
            const double side_dir = k * 0.5 * std::numbers::pi;  // outward normal angle of side k
            const Eigen::Vector2d nout(std::cos(side_dir), std::sin(side_dir));
            const Eigen::Vector2d along(-nout.y(), nout.x());
            if (s <= straight[k]) {
                const Eigen::Vector2d start = centres[(k + 3) % 4] + rc * nout;
                p = start + s * along;
                n = nout;
                return;
            }
            s -= straight[k];
            const double arc = 0.5 * std::numbers::pi * rc;
            if (s <= arc) {
                const double phi = side_dir + s / rc;
                n = {std::cos(phi), std::sin(phi)};
                p = centres[k] + rc * n;
                return;
            }
            s -= arc;
        }
    }
};

struct AnalyticPrepParams {
    PrepOutline outline;
    double bottom_z_mm = -5.0;
    double margin_z_mm = 0.0;
    double scallop_mm =
        0.0;  ///< margin height + scallop·cos(2φ), φ the polar angle of the margin point
    double side_top_mm = 4.5;
    double dome_height_mm = 1.5;
    double dome_radius_mm = 9.0;
    double occlusal_reduction_mm = 2.0;
    double shoulder_width_mm = 1.0;
    double convergence_rad = 6.0 * std::numbers::pi / 180.0;
    double inner_corner_radius_mm = 0.0;  ///< fillet of the ledge–wall line angle
    /// The root narrows below the margin by this angle (both meshes share its rows exactly).
    double root_taper_rad = 0.0;
    /// The original crown bulges out above the margin by up to this much (removed by the prep).
    double crown_bulge_mm = 0.0;
    /// The untouched root of the preparation re-uses the original's vertices (as a designer that
    /// cuts the tooth along the margin does); implied by a taper or a bulge.
    bool share_root_rows = false;
    int columns = 256;
    double row_spacing_mm = 0.1;  ///< along the profile (ledge, wall, root)
    double noise_mm = 0.0;        ///< Gaussian noise along the normal of the prepared mesh only
    std::uint64_t seed = 1;
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();  ///< local → world
    bool with_pulp = false;
    double pulp_radius_mm = 1.5;
    double pulp_clearance_mm = 1.5;  ///< from the pulp's top to the prepared occlusal apex
};

struct AnalyticPrep {
    geo::TriMesh original, prepared, pulp;
    geo::Axis axis;                             ///< world: through the margin centre, occlusal
    std::vector<Eigen::Vector3d> margin;        ///< the outer margin ring (world)
    std::vector<Eigen::Vector3d> inner_margin;  ///< the sharp inner corner per column (world)
    double occlusal_apex_z_mm = 0.0;            ///< local
};

namespace detail {

inline void connect_rings(geo::MeshArrays& m, const std::vector<std::vector<std::uint32_t>>& rings,
                          std::uint32_t bottom, std::uint32_t top) {
    const std::size_t n = rings[0].size();
    for (std::size_t j = 0; j < n; ++j)
        m.triangles.push_back({bottom, rings[0][(j + 1) % n], rings[0][j]});
    for (std::size_t k = 0; k + 1 < rings.size(); ++k)
        for (std::size_t j = 0; j < n; ++j) {
            const std::uint32_t a = rings[k][j], b = rings[k][(j + 1) % n],
                                c = rings[k + 1][(j + 1) % n], d = rings[k + 1][j];
            m.triangles.push_back({a, b, c});
            m.triangles.push_back({a, c, d});
        }
    for (std::size_t j = 0; j < n; ++j)
        m.triangles.push_back({rings.back()[j], rings.back()[(j + 1) % n], top});
}

inline std::uint32_t add(geo::MeshArrays& m, const Eigen::Vector3d& p) {
    m.positions.push_back(p);
    return static_cast<std::uint32_t>(m.positions.size() - 1);
}

}  // namespace detail

/// Builds the original and the prepared tooth (and a pulp sphere) for `p`.
inline AnalyticPrep make_analytic_prep(const AnalyticPrepParams& p) {
    const int n = p.columns;
    const double half = 0.5 * p.convergence_rad;
    const double sa = std::sin(half), ca = std::cos(half);
    const double H = p.dome_height_mm, R2 = p.dome_radius_mm * p.dome_radius_mm;
    auto dome = [&](double x, double y) {
        return p.side_top_mm + H * (1.0 - (x * x + y * y) / R2);
    };
    const double r = p.inner_corner_radius_mm, w = p.shoulder_width_mm, d = p.occlusal_reduction_mm;
    const double L = r * (1.0 - sa) / ca;  // fillet tangent length from the sharp corner

    std::vector<Eigen::Vector2d> C(n), N(n);
    std::vector<double> zm(n);
    double max_radius = 0.0;
    for (int j = 0; j < n; ++j) {
        p.outline.at(static_cast<double>(j) / n, C[j], N[j]);
        zm[j] = p.margin_z_mm + p.scallop_mm * std::cos(2.0 * std::atan2(C[j].y(), C[j].x()));
        max_radius = std::max(max_radius, C[j].norm());
    }
    const int n_bottom = std::max(4, static_cast<int>(std::ceil(max_radius / 0.5)));
    const int n_root =
        std::max(2, static_cast<int>(std::ceil((p.margin_z_mm - p.scallop_mm - p.bottom_z_mm) /
                                               p.row_spacing_mm)));

    auto ring_of = [&](geo::MeshArrays& m, auto&& point_at) {
        std::vector<std::uint32_t> ring(n);
        for (int j = 0; j < n; ++j) ring[j] = detail::add(m, point_at(j));
        return ring;
    };
    // A shaped tooth (tapered root, bulging crown) shares the root rows between both meshes, so
    // that the untouched root is exactly the same surface; a straight one does not (its rows
    // differ, the vertical strips coincide anyway), which exercises the evaluator's other path.
    const bool shaped = p.root_taper_rad != 0.0 || p.crown_bulge_mm != 0.0 || p.share_root_rows;
    const double taper = std::tan(p.root_taper_rad);
    auto root_point = [&](int j, double z) {
        const Eigen::Vector2d xy = C[j] + (z - zm[j]) * taper * N[j];
        return Eigen::Vector3d(xy.x(), xy.y(), z);
    };
    auto root_rows = [&](geo::MeshArrays& m, std::vector<std::vector<std::uint32_t>>& rings) {
        for (int k = 1; k <= n_root; ++k)
            rings.push_back(ring_of(m, [&](int j) {
                return root_point(j, p.bottom_z_mm + (zm[j] - p.bottom_z_mm) * k / n_root);
            }));
    };
    auto bottom_part = [&](geo::MeshArrays& m, std::vector<std::vector<std::uint32_t>>& rings) {
        const std::uint32_t centre = detail::add(m, {0, 0, p.bottom_z_mm});
        for (int k = 1; k <= n_bottom; ++k) {
            const double s = static_cast<double>(k) / n_bottom;
            rings.push_back(ring_of(m, [&](int j) {
                const Eigen::Vector3d b = root_point(j, p.bottom_z_mm);
                return Eigen::Vector3d(s * b.x(), s * b.y(), p.bottom_z_mm);
            }));
        }
        return centre;
    };
    auto finish = [&](geo::MeshArrays& m) {
        for (auto& x : m.positions) x = p.frame * x;
        return *geo::build_trimesh(m);
    };

    AnalyticPrep out;
    // Original.
    {
        geo::MeshArrays m;
        std::vector<std::vector<std::uint32_t>> rings;
        const std::uint32_t bottom = bottom_part(m, rings);
        if (shaped) {
            root_rows(m, rings);
            const int n_crown = std::max(
                2, static_cast<int>(std::ceil((p.side_top_mm - p.margin_z_mm) / p.row_spacing_mm)));
            for (int k = 1; k <= n_crown; ++k)
                rings.push_back(ring_of(m, [&](int j) {
                    const double f = static_cast<double>(k) / n_crown;
                    const double top = dome(C[j].x(), C[j].y());
                    const Eigen::Vector2d xy =
                        C[j] + p.crown_bulge_mm * std::sin(std::numbers::pi * f) * N[j];
                    return Eigen::Vector3d(xy.x(), xy.y(), zm[j] + (top - zm[j]) * f);
                }));
        } else {
            const int n_side = std::max(
                2, static_cast<int>(std::ceil((p.side_top_mm - p.bottom_z_mm) / p.row_spacing_mm)));
            for (int k = 1; k <= n_side; ++k)
                rings.push_back(ring_of(m, [&](int j) {
                    const double top = dome(C[j].x(), C[j].y());
                    return Eigen::Vector3d(C[j].x(), C[j].y(),
                                           p.bottom_z_mm + (top - p.bottom_z_mm) * k / n_side);
                }));
        }
        const int n_dome =
            std::max(4, static_cast<int>(std::ceil(max_radius / p.row_spacing_mm / 2.0)));
        for (int k = 1; k < n_dome; ++k) {
            const double s = 1.0 - static_cast<double>(k) / n_dome;
            rings.push_back(ring_of(m, [&](int j) {
                const Eigen::Vector2d xy = s * C[j];
                return Eigen::Vector3d(xy.x(), xy.y(), dome(xy.x(), xy.y()));
            }));
        }
        const std::uint32_t top = detail::add(m, {0, 0, dome(0, 0)});
        detail::connect_rings(m, rings, bottom, top);
        out.original = finish(m);
    }
    // Prepared.
    {
        geo::MeshArrays m;
        std::vector<std::vector<std::uint32_t>> rings;
        const std::uint32_t bottom = bottom_part(m, rings);
        root_rows(m, rings);
        auto at = [&](int j, double delta, double z) {
            const Eigen::Vector2d xy = C[j] - delta * N[j];
            return Eigen::Vector3d(xy.x(), xy.y(), z);
        };
        // Ledge (flat part), fillet, wall: profile (δ, z − zm) per column.
        const int n_ledge =
            w - L > 1e-6 ? std::max(2, static_cast<int>(std::ceil((w - L) / p.row_spacing_mm))) : 0;
        for (int k = 1; k <= n_ledge; ++k)
            rings.push_back(ring_of(m, [&](int j) { return at(j, (w - L) * k / n_ledge, zm[j]); }));
        if (r > 0.0) {
            const double arc = r * (0.5 * std::numbers::pi - half);
            const int n_fillet =
                std::max(4, static_cast<int>(std::ceil(arc / (0.5 * p.row_spacing_mm))));
            for (int k = 1; k <= n_fillet; ++k) {
                const double phi =
                    -0.5 * std::numbers::pi + (0.5 * std::numbers::pi - half) * k / n_fillet;
                rings.push_back(ring_of(m, [&](int j) {
                    return at(j, w - L + r * std::cos(phi), zm[j] + r + r * std::sin(phi));
                }));
            }
        }
        // Wall top per column: where the wall meets the shifted dome.
        std::vector<double> s_top(n);
        double longest = 0.0;
        for (int j = 0; j < n; ++j) {
            auto g = [&](double s) {
                const Eigen::Vector3d q = at(j, w + (L + s) * sa, zm[j] + (L + s) * ca);
                return q.z() - (dome(q.x(), q.y()) - d);
            };
            double lo = 0.0, hi = 30.0;
            for (int it = 0; it < 100; ++it) (g(0.5 * (lo + hi)) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
            s_top[j] = 0.5 * (lo + hi);
            longest = std::max(longest, s_top[j]);
        }
        const int n_wall = std::max(4, static_cast<int>(std::ceil(longest / p.row_spacing_mm)));
        for (int k = 1; k <= n_wall; ++k)
            rings.push_back(ring_of(m, [&](int j) {
                const double s = s_top[j] * k / n_wall;
                return at(j, w + (L + s) * sa, zm[j] + (L + s) * ca);
            }));
        std::vector<Eigen::Vector2d> B(n);
        for (int j = 0; j < n; ++j) B[j] = m.positions[rings.back()[j]].head<2>();
        const int n_occ =
            std::max(4, static_cast<int>(std::ceil(max_radius / p.row_spacing_mm / 2.0)));
        for (int k = 1; k < n_occ; ++k) {
            const double s = 1.0 - static_cast<double>(k) / n_occ;
            rings.push_back(ring_of(m, [&](int j) {
                const Eigen::Vector2d xy = s * B[j];
                return Eigen::Vector3d(xy.x(), xy.y(), dome(xy.x(), xy.y()) - d);
            }));
        }
        out.occlusal_apex_z_mm = dome(0, 0) - d;
        const std::uint32_t top = detail::add(m, {0, 0, out.occlusal_apex_z_mm});
        detail::connect_rings(m, rings, bottom, top);
        for (int j = 0; j < n; ++j) {
            out.margin.push_back(p.frame * Eigen::Vector3d(C[j].x(), C[j].y(), zm[j]));
            out.inner_margin.push_back(p.frame * at(j, w, zm[j]));
        }
        if (p.noise_mm > 0.0) {
            std::vector<Eigen::Vector3d> vn(m.positions.size(), Eigen::Vector3d::Zero());
            for (const auto& t : m.triangles) {
                const Eigen::Vector3d fn = (m.positions[t[1]] - m.positions[t[0]])
                                               .cross(m.positions[t[2]] - m.positions[t[0]]);
                for (int c = 0; c < 3; ++c) vn[t[c]] += fn;
            }
            std::mt19937_64 rng(p.seed);
            std::normal_distribution<double> noise(0.0, p.noise_mm);
            for (std::size_t i = 0; i < m.positions.size(); ++i)
                m.positions[i] += noise(rng) * vn[i].normalized();
        }
        out.prepared = finish(m);
    }
    if (p.with_pulp) {
        geo::MeshArrays s = geo::make_icosphere(4, p.pulp_radius_mm);
        const Eigen::Vector3d centre(
            0, 0, out.occlusal_apex_z_mm - p.pulp_clearance_mm - p.pulp_radius_mm);
        for (auto& x : s.positions) x = p.frame * (x + centre);
        out.pulp = *geo::build_trimesh(s);
    }
    out.axis.origin = p.frame * Eigen::Vector3d(0, 0, p.margin_z_mm);
    out.axis.direction = p.frame.linear() * Eigen::Vector3d::UnitZ();
    return out;
}

/// A rigid frame like the real data's: +y occlusal, tilted a few degrees, moved off the origin.
inline Eigen::Isometry3d y_up_tilted_frame(double tilt_rad = 8.0 * std::numbers::pi / 180.0) {
    Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
    f.translate(Eigen::Vector3d(12.0, -4.0, 30.0));
    f.rotate(Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d(1, 0, 1).normalized()));
    f.rotate(Eigen::AngleAxisd(-0.5 * std::numbers::pi,
                               Eigen::Vector3d::UnitX()));  // local +z → world +y
    f.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
    return f;
}

}  // namespace crownprep::fixtures
