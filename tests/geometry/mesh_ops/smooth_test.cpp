#include "geometry/mesh_ops/smooth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"

namespace crownprep::geo {
namespace {

/// Standard deviation of the vertex radii: the noise, whatever the mean radius.
double radial_noise(const TriMesh& m) {
    double s = 0, s2 = 0;
    for (auto v : m.vertices()) {
        const double r = to_eigen(m.point(v)).norm();
        s += r;
        s2 += r * r;
    }
    const double n = double(m.n_vertices());
    return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
}

TEST(TaubinSmooth, KeepsVolumeWhileRemovingNoise) {
    TriMesh m = fixtures::icosphere(4, 5.0);
    const double v0 = *analyze_mesh(m).volume_mm3;
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (auto v : m.vertices()) {
        const Eigen::Vector3d p = to_eigen(m.point(v));
        m.set_point(v, to_point(p + noise(rng) * p.normalized()));
    }
    const double noisy = radial_noise(m);
    taubin_smooth(m, 10);
    const double smooth = radial_noise(m);
    EXPECT_LT(smooth, 0.5 * noisy);
    EXPECT_NEAR(*analyze_mesh(m).volume_mm3, v0, 0.005 * v0);
}

TEST(TaubinSmooth, BoundaryStaysAndDegenerateInputIsFine) {
    TriMesh cyl = fixtures::open_cylinder(2.0, 3.0, 24);
    std::vector<Eigen::Vector3d> before;
    for (auto v : cyl.vertices()) before.push_back(to_eigen(cyl.point(v)));
    taubin_smooth(cyl, 5);
    for (auto v : cyl.vertices()) {
        if (cyl.is_boundary(v)) {
            EXPECT_EQ(to_eigen(cyl.point(v)), before[std::size_t(v.idx())]);
        }
    }

    TriMesh empty;
    taubin_smooth(empty, 3);
    EXPECT_EQ(empty.n_vertices(), 0u);
    TriMesh tet = fixtures::tetrahedron();
    const auto p0 = tet.point(tet.vertex_handle(0));
    taubin_smooth(tet, 0);
    EXPECT_EQ(tet.point(tet.vertex_handle(0)), p0);
}

}  // namespace
}  // namespace crownprep::geo
