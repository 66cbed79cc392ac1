#pragma once
// A synthetic "crown in gingiva": a surface of revolution (dome on a vertical wall meeting an outer
// annulus in a concave 90° crease at r = crown_radius), with a wavy height w(θ) = wave·sin(2θ) added,
// open at the outer rim like a scan. The true margin is the crease: r = R, z = w(θ).

#include <Eigen/Core>

#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::testing {

struct CrownFixture {
    geo::TriMesh mesh;
    double radius = 5.0, wall = 3.0, wave = 0.8;
    Eigen::Vector3d margin_point(double theta) const {
        return {radius * std::cos(theta), radius * std::sin(theta), wave * std::sin(2 * theta)};
    }
    std::vector<Eigen::Vector3d> true_margin(int n = 2000) const {
        std::vector<Eigen::Vector3d> p;
        for (int i = 0; i < n; ++i) p.push_back(margin_point(2 * std::numbers::pi * i / n));
        return p;
    }
    Eigen::Vector3d top() const { return {0, 0, wall + radius}; }
};

/// `spacing_mm` ~ edge length (0.1 → ~100k triangles, 0.05 → ~400k).
inline CrownFixture crown_fixture(double spacing_mm = 0.1, double radius = 5.0, double wall = 3.0,
                                  double wave = 0.8, double annulus = 4.0) {
    CrownFixture c;
    c.radius = radius;
    c.wall = wall;
    c.wave = wave;
    // Profile (r, z) from the apex down the dome, down the wall, out along the annulus.
    std::vector<std::pair<double, double>> prof;
    const double pi = std::numbers::pi;
    const int nd = std::max(4, static_cast<int>(std::ceil(0.5 * pi * radius / spacing_mm)));
    for (int i = 1; i <= nd; ++i) {
        const double a = 0.5 * pi * i / nd;
        prof.emplace_back(radius * std::sin(a), wall + radius * std::cos(a));
    }
    const int nw = std::max(2, static_cast<int>(std::ceil(wall / spacing_mm)));
    for (int i = 1; i <= nw; ++i) prof.emplace_back(radius, wall * (1.0 - static_cast<double>(i) / nw));
    const int na = std::max(2, static_cast<int>(std::ceil(annulus / spacing_mm)));
    for (int i = 1; i <= na; ++i) prof.emplace_back(radius + annulus * i / na, 0.0);
    const int nt = std::max(8, static_cast<int>(std::ceil(2 * pi * radius / spacing_mm)));
    geo::MeshArrays s;
    s.positions.emplace_back(0.0, 0.0, wall + radius);
    for (const auto& [r, z] : prof)
        for (int j = 0; j < nt; ++j) {
            const double t = 2 * pi * j / nt;
            s.positions.emplace_back(r * std::cos(t), r * std::sin(t), z + wave * std::sin(2 * t));
        }
    auto id = [&](std::size_t ring, int j) { return static_cast<std::uint32_t>(1 + ring * nt + (j % nt)); };
    for (int j = 0; j < nt; ++j) s.triangles.push_back({0, id(0, j), id(0, j + 1)});
    for (std::size_t k = 0; k + 1 < prof.size(); ++k)
        for (int j = 0; j < nt; ++j) {
            s.triangles.push_back({id(k, j), id(k + 1, j), id(k + 1, j + 1)});
            s.triangles.push_back({id(k, j), id(k + 1, j + 1), id(k, j + 1)});
        }
    c.mesh = *geo::build_trimesh(s);
    c.mesh.update_normals();
    return c;
}

/// Mean and max of the distances from each point of `a` to the polyline `b` (closed).
inline std::pair<double, double> polyline_deviation(const std::vector<Eigen::Vector3d>& a,
                                                    const std::vector<Eigen::Vector3d>& b) {
    double sum = 0.0, mx = 0.0;
    for (const auto& p : a) {
        double best = 1e300;
        for (std::size_t i = 0; i < b.size(); ++i) {
            const Eigen::Vector3d& u = b[i];
            const Eigen::Vector3d& v = b[(i + 1) % b.size()];
            const Eigen::Vector3d e = v - u;
            const double t = std::clamp((p - u).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
            best = std::min(best, (u + t * e - p).norm());
        }
        sum += best;
        mx = std::max(mx, best);
    }
    return {sum / static_cast<double>(a.size()), mx};
}

}  // namespace crownprep::testing
