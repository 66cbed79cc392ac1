#include "geometry/volume/volume_slice.h"

#include <algorithm>

namespace crownprep::geo {

int fixed_index_of(SliceAxis axis) {
    switch (axis) {
        case SliceAxis::Axial:
            return 2;
        case SliceAxis::Coronal:
            return 1;
        case SliceAxis::Sagittal:
            return 0;
    }
    return 2;
}

std::array<int, 2> image_indices_of(SliceAxis axis) {
    switch (axis) {
        case SliceAxis::Axial:
            return {0, 1};
        case SliceAxis::Coronal:
            return {0, 2};
        case SliceAxis::Sagittal:
            return {1, 2};
    }
    return {0, 1};
}

SliceImage extract_slice(const Volume& volume, SliceAxis axis, int index) {
    const int fixed = fixed_index_of(axis);
    const auto [iu, iv] = image_indices_of(axis);
    SliceImage out;
    out.width = volume.dims[iu];
    out.height = volume.dims[iv];
    out.pixel_mm_u = volume.spacing_mm[iu];
    out.pixel_mm_v = volume.spacing_mm[iv];
    if (volume.num_voxels() == 0 || volume.hu.size() != volume.num_voxels()) return out;
    index = std::clamp(index, 0, volume.dims[fixed] - 1);
    out.hu.resize(static_cast<std::size_t>(out.width) * out.height);
    std::array<int, 3> ijk{};
    ijk[fixed] = index;
    for (int v = 0; v < out.height; ++v) {
        ijk[iv] = v;
        for (int u = 0; u < out.width; ++u) {
            ijk[iu] = u;
            out.hu[static_cast<std::size_t>(v) * out.width + u] = volume.at(ijk[0], ijk[1], ijk[2]);
        }
    }
    return out;
}

std::array<Eigen::Vector3d, 4> slice_corners(const VoxelGrid& grid, SliceAxis axis, int index) {
    const int fixed = fixed_index_of(axis);
    const auto [iu, iv] = image_indices_of(axis);
    const double w = grid.dims[iu] - 0.5, h = grid.dims[iv] - 0.5;
    const double uv[4][2] = {{-0.5, -0.5}, {w, -0.5}, {w, h}, {-0.5, h}};
    std::array<Eigen::Vector3d, 4> out;
    for (int c = 0; c < 4; ++c) {
        Eigen::Vector3d ijk;
        ijk[fixed] = index;
        ijk[iu] = uv[c][0];
        ijk[iv] = uv[c][1];
        out[c] = grid.voxel_to_patient(ijk);
    }
    return out;
}

std::vector<Eigen::Vector3f> to_voxel_coordinates(const MeshArrays& mesh,
                                                  const Eigen::Isometry3d& mesh_to_patient,
                                                  const VoxelGrid& grid) {
    // One affine map for every vertex: patient → voxel is (D·S)^-1 (p - o).
    const Eigen::Matrix3d to_voxel = (grid.direction * grid.spacing_mm.asDiagonal()).inverse();
    const Eigen::Matrix3d linear = to_voxel * mesh_to_patient.linear();
    const Eigen::Vector3d offset = to_voxel * (mesh_to_patient.translation() - grid.origin_mm);
    std::vector<Eigen::Vector3f> out;
    out.reserve(mesh.positions.size());
    for (const auto& p : mesh.positions) out.push_back((linear * p + offset).cast<float>());
    return out;
}

std::vector<Eigen::Vector2f> slice_contour(
    const std::vector<Eigen::Vector3f>& voxel_positions,
    const std::vector<std::array<std::uint32_t, 3>>& triangles, SliceAxis axis, int index) {
    const int fixed = fixed_index_of(axis);
    const auto [iu, iv] = image_indices_of(axis);
    const float plane = static_cast<float>(index);
    std::vector<Eigen::Vector2f> out;
    const std::size_t nv = voxel_positions.size();
    for (const auto& t : triangles) {
        if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
        const Eigen::Vector3f* p[3] = {&voxel_positions[t[0]], &voxel_positions[t[1]],
                                       &voxel_positions[t[2]]};
        float d[3];
        for (int c = 0; c < 3; ++c) d[c] = (*p[c])[fixed] - plane;
        // Vertices exactly on the plane count as above it, so a shared vertex yields each
        // crossing once and a triangle in the plane yields none.
        const bool above[3] = {d[0] >= 0.0f, d[1] >= 0.0f, d[2] >= 0.0f};
        if (above[0] == above[1] && above[1] == above[2]) continue;
        int found = 0;
        Eigen::Vector2f ends[2];
        for (int e = 0; e < 3 && found < 2; ++e) {
            const int a = e, b = (e + 1) % 3;
            if (above[a] == above[b]) continue;
            const float s = d[a] / (d[a] - d[b]);
            const Eigen::Vector3f q = *p[a] + s * (*p[b] - *p[a]);
            ends[found++] = Eigen::Vector2f(q[iu], q[iv]);
        }
        if (found == 2) {
            out.push_back(ends[0]);
            out.push_back(ends[1]);
        }
    }
    return out;
}

}  // namespace crownprep::geo
