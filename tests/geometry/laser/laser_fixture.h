#pragma once
// Test-only shapes for the laser tests: closed solids lofted through stacked polygon rings (a
// box with a box preparation, a cylinder with a convergent preparation, a leaning preparation
// with an undercut), and helpers to look at a planned path in the beam's frame.

#include <Eigen/Core>

#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/laser/laser_path.h"
#include "geometry/volume/distance_transform.h"

namespace crownprep::laser_fixture {

using geo::MeshArrays;
using geo::TriMesh;

/// A ring of the loft: a polygon (counter-clockwise seen from +z, star-shaped about `centre`)
/// at height z. Consecutive rings must have the same number of vertices.
struct Ring {
    double z = 0.0;
    std::vector<Eigen::Vector2d> polygon;
};

/// Square of half-size `half` centred at c, `per_side` vertices per side, counter-clockwise
/// from the corner (-half, -half). Concentric squares with equal per_side correspond radially.
inline std::vector<Eigen::Vector2d> square(double half, int per_side = 4,
                                           const Eigen::Vector2d& c = Eigen::Vector2d::Zero()) {
    std::vector<Eigen::Vector2d> p;
    const Eigen::Vector2d corners[4] = {{-half, -half}, {half, -half}, {half, half}, {-half, half}};
    for (int s = 0; s < 4; ++s)
        for (int k = 0; k < per_side; ++k) {
            const double t = double(k) / per_side;
            p.push_back(c + (1 - t) * corners[s] + t * corners[(s + 1) % 4]);
        }
    return p;
}

inline std::vector<Eigen::Vector2d> circle(double r, int n,
                                           const Eigen::Vector2d& c = Eigen::Vector2d::Zero()) {
    std::vector<Eigen::Vector2d> p;
    for (int k = 0; k < n; ++k) {
        const double a = 2 * std::numbers::pi * k / n;
        p.push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    return p;
}

/// Closed, outward-oriented solid through the rings (fan caps at the first and last).
inline MeshArrays loft_arrays(const std::vector<Ring>& rings) {
    MeshArrays m;
    const std::size_t n = rings.front().polygon.size();
    for (const Ring& r : rings)
        for (const auto& p : r.polygon) m.positions.push_back({p.x(), p.y(), r.z});
    const auto centre = [&](const Ring& r) {
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (const auto& p : r.polygon) c += p;
        return Eigen::Vector3d(c.x() / double(n), c.y() / double(n), r.z);
    };
    const std::uint32_t cb = std::uint32_t(m.positions.size());
    m.positions.push_back(centre(rings.front()));
    const std::uint32_t ct = std::uint32_t(m.positions.size());
    m.positions.push_back(centre(rings.back()));
    const auto at = [&](std::size_t ring, std::size_t k) {
        return std::uint32_t(ring * n + k % n);
    };
    for (std::size_t k = 0; k < n; ++k) {
        m.triangles.push_back({cb, at(0, k + 1), at(0, k)});
        m.triangles.push_back({ct, at(rings.size() - 1, k), at(rings.size() - 1, k + 1)});
        for (std::size_t r = 0; r + 1 < rings.size(); ++r) {
            m.triangles.push_back({at(r, k), at(r, k + 1), at(r + 1, k + 1)});
            m.triangles.push_back({at(r, k), at(r + 1, k + 1), at(r + 1, k)});
        }
    }
    return m;
}

inline TriMesh loft(const std::vector<Ring>& rings) {
    auto m = geo::build_trimesh(loft_arrays(rings));
    return std::move(*m);
}

/// Box tooth [-5, 5]² x [-2, 5] and its box preparation: a 6 x 6 core up to z = 3 on the
/// full-width base below z = 0 (occlusal reduction 2 mm, shoulder 2 mm, vertical walls).
/// Removal: 10·10·2 + (100 - 36)·3 = 392 mm³.
inline TriMesh box_original() {
    return loft({{-2, square(5)}, {5, square(5)}});
}
inline TriMesh box_prepared() {
    return loft({{-2, square(5)}, {0, square(5)}, {0, square(3)}, {3, square(3)}});
}
inline constexpr double kBoxRemoval = 392.0;

/// A small dentine block [-1.5, 1.5]² x [-1, 0.5] and its preparation: a 2 x 2 core up to
/// z = 0.2 on the full-width base below z = -0.1 (removal 9·0.6 - 4·0.3 = 4.2 mm³); a few layers,
/// fast enough for API tests.
inline TriMesh small_original() {
    return loft({{-1, square(1.5)}, {0.5, square(1.5)}});
}
inline TriMesh small_prepared() {
    return loft({{-1, square(1.5)}, {-0.1, square(1.5)}, {-0.1, square(1.0)}, {0.2, square(1.0)}});
}

/// Cylinder tooth r = 5, z in [-2, 6], and a preparation: shoulder 1 mm wide at z = 0, walls
/// converging by `convergence` (total), flat occlusal surface at z = 4 (reduction 2 mm).
inline TriMesh cylinder_original(int n = 192) {
    return loft({{-2, circle(5, n)}, {6, circle(5, n)}});
}
inline double cylinder_top_radius(double convergence) {
    return 4.0 - 4.0 * std::tan(convergence / 2);
}
inline TriMesh cylinder_prepared(double convergence, int n = 192) {
    return loft({{-2, circle(5, n)},
                 {0, circle(5, n)},
                 {0, circle(4, n)},
                 {4, circle(cylinder_top_radius(convergence), n)}});
}
/// Removal of the cylinder case (frustum volume subtracted), mm³.
inline double cylinder_removal(double convergence) {
    const double r1 = cylinder_top_radius(convergence);
    const double frustum = std::numbers::pi * 4.0 / 3.0 * (16.0 + 4.0 * r1 + r1 * r1);
    return std::numbers::pi * 25.0 * 6.0 - frustum;
}

/// A preparation on the cylinder whose core leans by `lean` towards +x (its walls converge by
/// `convergence` total about the leaning line): along the z axis its +x wall overhangs the
/// shoulder.
inline TriMesh leaning_prepared(double lean, double convergence, int n = 192) {
    const double top = 4.0 - 4.0 * std::tan(convergence / 2);
    const Eigen::Vector2d shift(4.0 * std::tan(lean), 0.0);
    return loft(
        {{-2, circle(5, n)}, {0, circle(5, n)}, {0, circle(4, n)}, {4, circle(top, n, shift)}});
}

/// Distances (mm) from the cells of a raster in the (x, y) plane to the nearest laser-on mark of
/// `layer` active in `pass` (the marks drawn into the raster, then an exact distance transform).
struct MarkDistances {
    Eigen::Vector2d lo = Eigen::Vector2d::Zero();
    double pitch = 0.005;
    int nx = 0, ny = 0;
    std::vector<double> values;
    Eigen::Vector2d position(std::size_t k) const {
        return lo +
               pitch * Eigen::Vector2d(double(k % std::size_t(nx)), double(k / std::size_t(nx)));
    }
};
/// Distance to the marks of `pass` (every pass where pass <= 0) on a raster over [lo, hi].
inline MarkDistances distance_to_marks(const geo::PathLayer& layer, int pass,
                                       const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                       double pitch) {
    MarkDistances out;
    out.lo = lo;
    out.pitch = pitch;
    out.nx = int(std::ceil((hi.x() - lo.x()) / pitch)) + 1;
    out.ny = int(std::ceil((hi.y() - lo.y()) / pitch)) + 1;
    std::vector<std::uint8_t> mask(std::size_t(out.nx) * std::size_t(out.ny), 0);
    for (const geo::PathPolyline& pl : layer.polylines) {
        if (!pl.laser || (pass > 0 && !pl.active(pass))) continue;
        for (std::size_t s = 0; s + 1 < pl.points.size(); ++s) {
            const Eigen::Vector2d a = pl.points[s].head<2>(), b = pl.points[s + 1].head<2>();
            const int steps = int(std::ceil((b - a).norm() / (0.5 * pitch))) + 1;
            for (int q = 0; q <= steps; ++q) {
                const Eigen::Vector2d p = a + (b - a) * (double(q) / steps);
                const int i = int(std::lround((p.x() - lo.x()) / pitch)),
                          j = int(std::lround((p.y() - lo.y()) / pitch));
                if (i >= 0 && j >= 0 && i < out.nx && j < out.ny)
                    mask[std::size_t(i) + std::size_t(out.nx) * std::size_t(j)] = 1;
            }
        }
    }
    auto d2 = geo::squared_distance_transform(mask, {out.nx, out.ny, 1},
                                              Eigen::Vector3d(pitch, pitch, pitch));
    out.values.resize(mask.size());
    for (std::size_t k = 0; k < mask.size(); ++k) out.values[k] = std::sqrt((*d2)[k]);
    return out;
}

}  // namespace crownprep::laser_fixture
