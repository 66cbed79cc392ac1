#include "geometry/volume/enamel.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "geometry/mesh_ops/components.h"
#include "geometry/spatial/bvh.h"
#include "geometry/volume/iso_surface.h"

namespace crownprep::geo {

Result<TriMesh> segment_enamel(const Volume& volume, const TriMesh& tooth,
                               const EnamelOptions& options, const Progress& progress) {
    if (auto v = validate_volume(volume); !v) return v.error();
    if (!std::isfinite(options.enamel_hu) || !(options.max_outside_mm >= 0.0) ||
        !(options.min_inside_fraction >= 0.0 && options.min_inside_fraction <= 1.0) ||
        !(options.min_component_mm3 >= 0.0))
        return make_error(ErrorCode::InvalidInput, "enamel: options out of range");
    const MeshArrays t = to_arrays(tooth);
    if (t.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "enamel: the tooth is empty");

    // The tooth's box in voxel indices, two voxels wider, clamped to the volume.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& p : t.positions) {
        const Eigen::Vector3d ijk = volume.patient_to_voxel(p);
        lo = lo.cwiseMin(ijk);
        hi = hi.cwiseMax(ijk);
    }
    std::array<int, 3> first{}, dims{};
    for (int a = 0; a < 3; ++a) {
        const int f = std::clamp(static_cast<int>(std::floor(lo[a])) - 2, 0, volume.dims[a] - 1);
        const int l = std::clamp(static_cast<int>(std::ceil(hi[a])) + 2, 0, volume.dims[a] - 1);
        first[a] = f;
        dims[a] = l - f + 1;
    }
    VoxelGrid grid = volume.grid();
    grid.dims = dims;
    grid.origin_mm = volume.voxel_to_patient(Eigen::Vector3d(first[0], first[1], first[2]));
    std::vector<float> values(grid.num_voxels());
    std::size_t n = 0;
    for (int k = 0; k < dims[2]; ++k)
        for (int j = 0; j < dims[1]; ++j)
            for (int i = 0; i < dims[0]; ++i)
                values[n++] =
                    static_cast<float>(volume.at(first[0] + i, first[1] + j, first[2] + k));
    if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "cancelled");

    IsoSurfaceOptions iso;
    iso.outside_value = -1000.0;
    auto soup =
        extract_iso_surface(grid, std::span<const float>(values), options.enamel_hu, iso, progress);
    if (!soup) return soup.error();
    if (soup->num_triangles() == 0)
        return make_error(ErrorCode::NotFound,
                          "enamel: no voxel of the tooth's box reaches " +
                              std::to_string(static_cast<int>(options.enamel_hu)) +
                              " HU (an uncalibrated scan, or a tooth without enamel)");
    auto mesh = build_trimesh(*soup);
    if (!mesh) return mesh.error();

    // Keep the shells that lie in this tooth: signed distance by the nearest triangle's normal.
    const TriangleBvh bvh(t);
    std::vector<Eigen::Vector3d> normals(t.num_triangles());
    for (std::size_t f = 0; f < t.num_triangles(); ++f) {
        const auto& tri = t.triangles[f];
        normals[f] = (t.positions[tri[1]] - t.positions[tri[0]])
                         .cross(t.positions[tri[2]] - t.positions[tri[0]]);
    }
    MeshArrays kept;
    for (const TriMesh& part : split_components(*mesh)) {
        if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "cancelled");
        const double volume_mm3 = signed_volume(part);
        if (!(volume_mm3 >= options.min_component_mm3)) continue;  // specks, inner cavities
        const MeshArrays a = to_arrays(part);
        std::size_t inside = 0, tested = 0;
        const std::size_t stride = std::max<std::size_t>(1, a.positions.size() / 400);
        for (std::size_t v = 0; v < a.positions.size(); v += stride, ++tested) {
            const auto cp = bvh.closest_point(a.positions[v]);
            const bool in = (a.positions[v] - cp->point).dot(normals[cp->triangle]) <= 0.0;
            if (in || cp->distance <= options.max_outside_mm) ++inside;
        }
        if (static_cast<double>(inside) < options.min_inside_fraction * static_cast<double>(tested))
            continue;
        append(kept, a);
    }
    if (kept.triangles.empty())
        return make_error(ErrorCode::NotFound,
                          "enamel: nothing at or above " +
                              std::to_string(static_cast<int>(options.enamel_hu)) +
                              " HU lies in the tooth");
    return build_trimesh(kept);
}

}  // namespace crownprep::geo
