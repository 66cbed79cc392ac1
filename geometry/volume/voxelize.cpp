#include "geometry/volume/voxelize.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "geometry/volume/distance_transform.h"
#include "geometry/volume/triangle_columns.h"

namespace crownprep::geo {

namespace {

/// Mesh vertices in patient space (mm) and in continuous voxel coordinates.
struct GridMesh {
    std::vector<Eigen::Vector3d> patient;
    std::vector<Eigen::Vector3d> index;
    std::vector<std::array<std::uint32_t, 3>> triangles;
};

Result<GridMesh> place_mesh(const TriMesh& mesh, const Eigen::Isometry3d& mesh_to_patient, const VoxelGrid& grid) {
    if (auto ok = validate_grid(grid); !ok) return ok.error();
    MeshArrays soup = to_arrays(mesh);
    if (soup.triangles.empty()) return Error{ErrorCode::InvalidInput, "voxelize: the mesh has no triangles"};
    GridMesh out;
    out.triangles = std::move(soup.triangles);
    const Eigen::Matrix3d to_index = (grid.direction * grid.spacing_mm.asDiagonal()).inverse();
    out.patient.reserve(soup.positions.size());
    out.index.reserve(soup.positions.size());
    for (std::size_t v = 0; v < soup.positions.size(); ++v) {
        const Eigen::Vector3d p = mesh_to_patient * soup.positions[v];
        if (!p.allFinite())
            return Error{ErrorCode::InvalidInput, "voxelize: vertex " + std::to_string(v) + " is not finite"};
        out.patient.push_back(p);
        out.index.push_back(to_index * (p - grid.origin_mm));
    }
    return out;
}

/// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double sq_dist_point_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d& c) {
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double v = d1 / (d1 - d3);
        return (ap - v * ab).squaredNorm();
    }
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double w = d2 / (d2 - d6);
        return (ap - w * ac).squaredNorm();
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - w * (c - b)).squaredNorm();
    }
    const double denom = 1.0 / (va + vb + vc);
    const double v = vb * denom, w = vc * denom;
    return (ap - ab * v - ac * w).squaredNorm();
}

Result<std::vector<std::uint8_t>> voxelize_placed(const GridMesh& gm, const VoxelGrid& grid, Report* report) {
    const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    struct Crossing {
        std::uint32_t column;
        double k;
    };
    std::vector<Crossing> crossings;
    for (const auto& t : gm.triangles)
        for_each_triangle_column(gm.index[t[0]], gm.index[t[1]], gm.index[t[2]], nx, ny, [&](int i, int j, double k) {
            crossings.push_back({std::uint32_t(std::size_t(j) * std::size_t(nx) + std::size_t(i)), k});
        });
    std::sort(crossings.begin(), crossings.end(), [](const Crossing& x, const Crossing& y) {
        return x.column != y.column ? x.column < y.column : x.k < y.k;
    });
    std::vector<std::uint8_t> mask(grid.num_voxels(), 0);
    const std::size_t plane = std::size_t(nx) * std::size_t(ny);
    std::size_t odd = 0;
    for (std::size_t s = 0; s < crossings.size();) {
        std::size_t e = s;
        while (e < crossings.size() && crossings[e].column == crossings[s].column) ++e;
        std::size_t count = e - s;
        if (count % 2) {
            ++odd;
            --count;
        }
        for (std::size_t q = s; q + 1 < s + count + 1 && q + 1 < e; q += 2) {
            const double z0 = crossings[q].k, z1 = crossings[q + 1].k;
            const int k0 = std::max(0, int(std::floor(std::max(z0, -1.0))) + 1);
            const int k1 = std::min(nz - 1, int(std::ceil(std::min(z1, double(nz)))) - 1);
            for (int k = k0; k <= k1; ++k)
                if (double(k) > z0 && double(k) < z1) mask[crossings[s].column + std::size_t(k) * plane] = 1;
        }
        s = e;
    }
    if (odd && report)
        report->warn("voxelize: " + std::to_string(odd) +
                     " voxel column(s) crossed the surface an odd number of times (mesh not closed?)");
    return mask;
}

}  // namespace

Result<std::vector<std::uint8_t>> voxelize_mesh(const TriMesh& mesh, const Eigen::Isometry3d& mesh_to_patient,
                                                const VoxelGrid& grid, Report* report) {
    auto placed = place_mesh(mesh, mesh_to_patient, grid);
    if (!placed) return placed.error();
    return voxelize_placed(*placed, grid, report);
}

double signed_distance_band_mm(const VoxelGrid& grid, const SignedDistanceOptions& options) {
    return options.band_mm > 0 ? options.band_mm : 1.5 * grid.spacing_mm.minCoeff();
}

Result<std::vector<float>> signed_distance_field(const TriMesh& mesh, const Eigen::Isometry3d& mesh_to_patient,
                                                 const VoxelGrid& grid, const SignedDistanceOptions& options,
                                                 Report* report) {
    auto placed = place_mesh(mesh, mesh_to_patient, grid);
    if (!placed) return placed.error();
    const GridMesh& gm = *placed;
    auto mask_r = voxelize_placed(gm, grid, report);
    if (!mask_r) return mask_r.error();
    const std::vector<std::uint8_t>& mask = *mask_r;
    const std::size_t n = mask.size();

    const double h = grid.spacing_mm.minCoeff();
    const double band = signed_distance_band_mm(grid, options);
    std::vector<std::uint8_t> outside(n);
    for (std::size_t t = 0; t < n; ++t) outside[t] = mask[t] ? 0 : 1;
    auto in_d2 = squared_distance_transform(outside, grid.dims, grid.spacing_mm);
    if (!in_d2) return in_d2.error();
    std::vector<float> sd(n);
    if (options.inside_depth_only) {
        for (std::size_t t = 0; t < n; ++t)
            sd[t] = mask[t] ? -float(std::max(std::sqrt((*in_d2)[t]) - 0.5 * h, 0.0)) : float(0.5 * h);
        return sd;
    }
    auto out_d2 = squared_distance_transform(mask, grid.dims, grid.spacing_mm);
    if (!out_d2) return out_d2.error();

    std::vector<std::uint8_t> in_band(n, 0);
    for (std::size_t t = 0; t < n; ++t) {
        const double d = std::sqrt(mask[t] ? (*in_d2)[t] : (*out_d2)[t]);
        const double approx = std::max(d - 0.5 * h, 0.0);
        sd[t] = float(mask[t] ? -approx : approx);
        in_band[t] = approx <= band ? 1 : 0;
    }

    // Exact distances in the band: visit, per triangle, the band voxels within `reach` of its box.
    const double reach = band + h;
    const Eigen::Matrix3d A = grid.direction * grid.spacing_mm.asDiagonal();
    const Eigen::Matrix3d to_index = A.inverse();
    Eigen::Vector3d reach_idx;
    for (int a = 0; a < 3; ++a) reach_idx[a] = reach * to_index.row(a).norm();
    std::vector<float> best(n, std::numeric_limits<float>::infinity());
    const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    for (const auto& t : gm.triangles) {
        const Eigen::Vector3d &ia = gm.index[t[0]], &ib = gm.index[t[1]], &ic = gm.index[t[2]];
        const Eigen::Vector3d lo = ia.cwiseMin(ib).cwiseMin(ic) - reach_idx;
        const Eigen::Vector3d hi = ia.cwiseMax(ib).cwiseMax(ic) + reach_idx;
        const int i0 = std::max(0, int(std::ceil(std::max(lo.x(), -1.0)))), i1 = std::min(nx - 1, int(std::floor(std::min(hi.x(), double(nx)))));
        const int j0 = std::max(0, int(std::ceil(std::max(lo.y(), -1.0)))), j1 = std::min(ny - 1, int(std::floor(std::min(hi.y(), double(ny)))));
        const int k0 = std::max(0, int(std::ceil(std::max(lo.z(), -1.0)))), k1 = std::min(nz - 1, int(std::floor(std::min(hi.z(), double(nz)))));
        const Eigen::Vector3d &pa = gm.patient[t[0]], &pb = gm.patient[t[1]], &pc = gm.patient[t[2]];
        for (int k = k0; k <= k1; ++k)
            for (int j = j0; j <= j1; ++j) {
                std::size_t idx = grid.index(i0, j, k);
                for (int i = i0; i <= i1; ++i, ++idx) {
                    if (!in_band[idx]) continue;
                    const Eigen::Vector3d p = grid.origin_mm + A * Eigen::Vector3d(i, j, k);
                    const float d2 = float(sq_dist_point_triangle(p, pa, pb, pc));
                    if (d2 < best[idx]) best[idx] = d2;
                }
            }
    }
    const float reach2 = float(reach * reach);
    for (std::size_t t = 0; t < n; ++t)
        if (in_band[t] && best[t] <= reach2) sd[t] = mask[t] ? -std::sqrt(best[t]) : std::sqrt(best[t]);
    return sd;
}

}  // namespace crownprep::geo
