#include "geometry/volume/volume.h"

#include <Eigen/LU>

#include <cmath>
#include <string>

namespace crownprep::geo {

namespace {
std::string vec_str(const Eigen::Vector3d& v) {
    return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}
}  // namespace

Eigen::Matrix4d VoxelGrid::voxel_to_patient_matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = direction * spacing_mm.asDiagonal();
    m.topRightCorner<3, 1>() = origin_mm;
    return m;
}

BoundingBox VoxelGrid::bounds() const {
    BoundingBox box;
    if (num_voxels() == 0) return box;
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d ijk((c & 1) ? dims[0] - 1 : 0, (c & 2) ? dims[1] - 1 : 0, (c & 4) ? dims[2] - 1 : 0);
        box.extend(voxel_to_patient(ijk));
    }
    return box;
}

Result<void> validate_grid(const VoxelGrid& g, std::size_t max_voxels) {
    for (int a = 0; a < 3; ++a)
        if (g.dims[a] <= 0)
            return Error{ErrorCode::InvalidInput, "volume dimension " + std::to_string(a) + " is " +
                                                      std::to_string(g.dims[a]) + " (must be > 0)"};
    const std::size_t n = g.num_voxels();
    if (n > max_voxels)
        return Error{ErrorCode::InvalidInput,
                     "volume of " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                         std::to_string(g.dims[2]) + " = " + std::to_string(n) + " voxels exceeds the limit of " +
                         std::to_string(max_voxels)};
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(g.spacing_mm[a]) || !(g.spacing_mm[a] > 0))
            return Error{ErrorCode::InvalidInput, "voxel spacing " + vec_str(g.spacing_mm) +
                                                      " mm must be finite and positive"};
    if (!g.origin_mm.allFinite())
        return Error{ErrorCode::InvalidInput, "volume origin " + vec_str(g.origin_mm) + " is not finite"};
    if (!g.direction.allFinite())
        return Error{ErrorCode::InvalidInput, "volume direction matrix is not finite"};
    for (int a = 0; a < 3; ++a)
        if (std::abs(g.direction.col(a).norm() - 1.0) > 1e-3)
            return Error{ErrorCode::InvalidInput, "direction column " + std::to_string(a) + " " +
                                                      vec_str(g.direction.col(a)) + " is not a unit vector"};
    if (std::abs(g.direction.determinant()) < 0.1)
        return Error{ErrorCode::InvalidInput, "direction matrix is (nearly) singular: axes are parallel"};
    return {};
}

Result<void> validate_volume(const Volume& v, std::size_t max_voxels) {
    if (auto ok = validate_grid(v.grid(), max_voxels); !ok) return ok;
    if (v.hu.size() != v.num_voxels())
        return Error{ErrorCode::InvalidInput, "volume holds " + std::to_string(v.hu.size()) +
                                                  " samples, its dimensions need " + std::to_string(v.num_voxels())};
    return {};
}

Result<Volume> make_volume(const VoxelGrid& grid, std::int16_t fill_hu, std::size_t max_voxels) {
    if (auto ok = validate_grid(grid, max_voxels); !ok) return ok.error();
    Volume v;
    v.dims = grid.dims;
    v.spacing_mm = grid.spacing_mm;
    v.origin_mm = grid.origin_mm;
    v.direction = grid.direction;
    v.hu.assign(grid.num_voxels(), fill_hu);
    return v;
}

double Volume::sample_hu(const Eigen::Vector3d& p, double outside_hu) const {
    const Eigen::Vector3d u = patient_to_voxel(p);
    if (!u.allFinite()) return outside_hu;
    const double fx = std::floor(u.x()), fy = std::floor(u.y()), fz = std::floor(u.z());
    // Far outside: avoid int overflow in the casts below.
    if (fx < -2 || fy < -2 || fz < -2 || fx > dims[0] + 1 || fy > dims[1] + 1 || fz > dims[2] + 1)
        return outside_hu;
    const int i0 = int(fx), j0 = int(fy), k0 = int(fz);
    const double tx = u.x() - fx, ty = u.y() - fy, tz = u.z() - fz;
    double acc = 0;
    for (int c = 0; c < 8; ++c) {
        const int i = i0 + (c & 1), j = j0 + ((c >> 1) & 1), k = k0 + ((c >> 2) & 1);
        const double w = ((c & 1) ? tx : 1 - tx) * ((c & 2) ? ty : 1 - ty) * ((c & 4) ? tz : 1 - tz);
        if (w == 0) continue;
        acc += w * (contains(i, j, k) ? double(at(i, j, k)) : outside_hu);
    }
    return acc;
}

}  // namespace crownprep::geo
