#pragma once
// Test-only: a simple full-crown preparation of any closed tooth, built as implicit solids on a
// voxel grid aligned with the long axis and polygonised with marching cubes, so that the
// original and the prepared tooth come out of the same grid and coincide where the preparation
// leaves the tooth alone (below the shoulder).
//
// Preparation (in the axis frame, z along the axis, shoulder at z_s):
//   below z_s the tooth is kept; above it the axial walls are the tooth's cross-section at z_s
//   eroded by the shoulder width and tapered inwards by half the convergence angle; the
//   occlusal surface is the original's top surface (seen along the axis) lowered by the
//   occlusal reduction. The stump below the shoulder is cut at z_s - stump (a flat cap), which
//   both meshes share.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/volume/distance_transform.h"
#include "geometry/volume/iso_surface.h"
#include "geometry/volume/voxelize.h"

namespace crownprep::laser_fixture {

struct PrepShape {
    double occlusal_reduction_mm = 2.0;
    double shoulder_mm = 1.0;
    double convergence_rad = 6.0 * 3.14159265358979323846 / 180.0;  ///< total
    double shoulder_height_mm = 0.0;  ///< z_s along the axis from axis.origin
    double stump_mm = 1.5;            ///< kept below the shoulder, then cut flat
    double pitch_mm = 0.08;           ///< voxel of the implicit solids
};

struct PreparedTooth {
    geo::TriMesh original;  ///< the tooth re-meshed on the grid (crown + stump)
    geo::TriMesh prepared;
    geo::Axis axis;
    double design_removal_mm3 = 0.0;  ///< from the voxels (a check, not exact)
};

/// Heights of `tooth` along `axis` (min, max).
inline std::pair<double, double> axial_extent(const geo::TriMesh& tooth, const geo::Axis& axis) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    const Eigen::Vector3d w = axis.direction.normalized();
    for (auto v : tooth.vertices()) {
        const double h = (geo::to_eigen(tooth.point(v)) - axis.origin).dot(w);
        lo = std::min(lo, h);
        hi = std::max(hi, h);
    }
    return {lo, hi};
}

inline PreparedTooth make_prepared(const geo::TriMesh& tooth, const geo::Axis& axis,
                                   const PrepShape& s) {
    PreparedTooth out;
    out.axis = axis;
    out.axis.direction.normalize();
    const Eigen::Vector3d w = out.axis.direction;
    Eigen::Vector3d u =
        (std::abs(w.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
    u = (u - u.dot(w) * w).normalized();
    const Eigen::Vector3d v = w.cross(u);
    // Frame bounds.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
    for (auto vh : tooth.vertices()) {
        const Eigen::Vector3d d = geo::to_eigen(tooth.point(vh)) - out.axis.origin;
        const Eigen::Vector3d f(d.dot(u), d.dot(v), d.dot(w));
        lo = lo.cwiseMin(f);
        hi = hi.cwiseMax(f);
    }
    const double p = s.pitch_mm;
    const double z_s = s.shoulder_height_mm, z_cut = z_s - s.stump_mm;
    geo::VoxelGrid g;
    g.spacing_mm = Eigen::Vector3d::Constant(p);
    g.direction.col(0) = u;
    g.direction.col(1) = v;
    g.direction.col(2) = w;
    const Eigen::Vector3d flo(lo.x() - 3 * p, lo.y() - 3 * p, z_cut);
    const Eigen::Vector3d fhi(hi.x() + 3 * p, hi.y() + 3 * p, hi.z() + 3 * p);
    for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = int(std::ceil((fhi[a] - flo[a]) / p)) + 1;
    g.origin_mm = out.axis.origin + flo.x() * u + flo.y() * v + flo.z() * w;
    auto sd = geo::signed_distance_field(tooth, Eigen::Isometry3d::Identity(), g);
    const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
    const auto at = [&](int i, int j, int k) {
        return std::size_t(i) +
               std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * std::size_t(k));
    };
    // The original's top surface along the axis, per grid column.
    std::vector<double> top(std::size_t(nx) * std::size_t(ny), -1e30);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            for (int k = nz - 2; k >= 0; --k) {
                const float a = (*sd)[at(i, j, k + 1)], b = (*sd)[at(i, j, k)];
                if (a >= 0 && b < 0) {
                    top[std::size_t(i) + std::size_t(nx) * std::size_t(j)] =
                        flo.z() + (k + a / (a - b)) * p;
                    break;
                }
            }
    // The cross-section at the shoulder and its signed 2-D distance (negative inside).
    const int ks = std::clamp(int(std::lround((z_s - flo.z()) / p)), 0, nz - 1);
    std::vector<std::uint8_t> in(std::size_t(nx) * std::size_t(ny)), outside(in.size());
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const bool inside = (*sd)[at(i, j, ks)] < 0;
            in[std::size_t(i) + std::size_t(nx) * std::size_t(j)] = inside;
            outside[std::size_t(i) + std::size_t(nx) * std::size_t(j)] = !inside;
        }
    auto d_out = geo::squared_distance_transform(in, {nx, ny, 1}, Eigen::Vector3d(p, p, p));
    auto d_in = geo::squared_distance_transform(outside, {nx, ny, 1}, Eigen::Vector3d(p, p, p));
    std::vector<double> d2(in.size());
    for (std::size_t c = 0; c < in.size(); ++c)
        d2[c] = in[c] ? -(std::sqrt((*d_in)[c]) - 0.5 * p) : std::sqrt((*d_out)[c]) - 0.5 * p;
    const double taper = std::tan(0.5 * s.convergence_rad);
    std::vector<float> fo(sd->size()), fp(sd->size());
    double removal = 0.0;
    for (int k = 0; k < nz; ++k) {
        const double z = flo.z() + k * p;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t c2 = std::size_t(i) + std::size_t(nx) * std::size_t(j);
                const double o = (*sd)[at(i, j, k)];
                const double wall = d2[c2] + s.shoulder_mm + (z - z_s) * taper;
                const double occl = z - (top[c2] - s.occlusal_reduction_mm);
                const double prep_solid = std::min(z - z_s, std::max(wall, occl));
                const double pv = std::max(o, prep_solid);
                fo[at(i, j, k)] = float(-o);
                fp[at(i, j, k)] = float(-pv);
                if (o < 0 && pv >= 0) removal += p * p * p;
            }
    }
    out.design_removal_mm3 = removal;
    geo::IsoSurfaceOptions iso;  // closed at the grid's border: the flat cut of the stump
    auto mo = geo::extract_iso_surface(g, fo, 0.0, iso);
    auto mp = geo::extract_iso_surface(g, fp, 0.0, iso);
    out.original = std::move(*geo::build_trimesh(*mo));
    out.prepared = std::move(*geo::build_trimesh(*mp));
    return out;
}

}  // namespace crownprep::laser_fixture
