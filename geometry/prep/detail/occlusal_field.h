#pragma once
// Internal to geometry/prep: the tooth's occlusal surface as a height field over the plane
// perpendicular to the axis. It is the part of the tooth seen from above along the axis (the
// upward-facing triangles that nothing covers), kept as the tooth's own triangles in the axis
// frame, so that the reduced occlusal surface (these triangles shifted by -reduction along the
// axis) is exactly the original's shape and the reduction is exact along the axis everywhere.
// Queries: the triangle above a point of the plane (a bucket grid), the surface height there, and
// a Gaussian-smoothed copy of the heights for the fissure smoothing.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo::prep_detail {

/// Largest overhang of the occlusal surface seen from above (mm) that the height field absorbs:
/// a fold this small (a triangle facing down between up-facing neighbours, as deforming or
/// remeshing a tooth leaves them) is untangled in the plane; larger overhangs stay errors. Well
/// under the 0.1-0.2 mm that preparation grading tolerates.
inline constexpr double kFoldToleranceMm = 0.02;

/// Untangles the small folds of the occlusal surface in the plane perpendicular to the axis: a
/// triangle above `min_z` that faces down (or is seen edge-on) while its three edge neighbours
/// face up gets the corner that needs the smallest move slid across its opposite edge (by at most
/// `tolerance_mm`, only in the plane, never breaking an up-facing neighbour). The surface itself
/// is not changed: callers keep the tooth's 3D positions and use `xy` for the planar
/// combinatorics only, so the cap stays the tooth's own surface exactly.
/// \param local  #V vertex positions in the axis frame (mm)
/// \param xy     #V planar positions, updated in place (initially local's x, y)
/// \return the number of corners moved.
std::size_t untangle_small_folds(const std::vector<Eigen::Vector3d>& local, const MeshArrays& tooth,
                                 double min_z, double tolerance_mm,
                                 std::vector<Eigen::Vector2d>& xy);

class OcclusalField {
  public:
    /// Where a vertical line meets the occlusal surface.
    struct Hit {
        std::uint32_t triangle = 0;                      ///< index into triangles()
        Eigen::Vector3d bary = Eigen::Vector3d::Zero();  ///< weights of its corners
    };

    /// \param local  #V tooth vertex positions in the axis frame (mm)
    /// \param tooth  the tooth (triangles index `local`)
    /// \param min_z  triangles wholly below this height (axis frame) are ignored (the roots)
    /// Errors: InvalidInput (no upward-facing triangle above min_z).
    [[nodiscard]] static Result<OcclusalField> build(const std::vector<Eigen::Vector3d>& local,
                                                     const MeshArrays& tooth, double min_z);

    /// The top triangle whose projection contains `xy` (the highest one if several do).
    std::optional<Hit> locate(const Eigen::Vector2d& xy) const;
    /// The same, starting from triangle `hint` (a recent answer nearby): a few steps across edges
    /// towards xy, then the bucket grid if that does not find it.
    std::optional<Hit> locate(const Eigen::Vector2d& xy, std::uint32_t hint) const;

    /// Height at a hit with per-vertex heights `z` (#top vertices).
    double height(const Hit& hit, const std::vector<double>& z) const {
        const auto& t = triangles_[hit.triangle];
        return hit.bary[0] * z[t[0]] + hit.bary[1] * z[t[1]] + hit.bary[2] * z[t[2]];
    }
    /// Gradient (dz/dx, dz/dy) of triangle `t` with per-vertex heights `z`.
    Eigen::Vector2d gradient(std::uint32_t t, const std::vector<double>& z) const;

    /// Per top vertex: the height of the occlusal surface smoothed by a Gaussian of standard
    /// deviation `sigma_mm` (sampled on a regular grid) minus the exact height; zeros for sigma 0.
    std::vector<double> smoothing_offsets(double sigma_mm) const;

    std::size_t num_vertices() const { return xy_.size(); }
    std::size_t num_triangles() const { return triangles_.size(); }
    /// Top triangles as top-vertex triples, counter-clockwise seen from +z.
    const std::vector<std::array<std::uint32_t, 3>>& triangles() const { return triangles_; }
    /// Neighbour across edge (t[k], t[k+1]) or -1 where the top surface ends.
    const std::vector<std::array<std::int32_t, 3>>& neighbours() const { return neighbours_; }
    const std::vector<Eigen::Vector2d>& xy() const { return xy_; }
    const std::vector<double>& z() const { return z_; }
    /// Top vertex → tooth vertex index.
    const std::vector<std::uint32_t>& tooth_vertex() const { return tooth_vertex_; }
    /// Top triangle → tooth triangle index.
    const std::vector<std::uint32_t>& tooth_triangle() const { return tooth_triangle_; }
    double mean_edge_mm() const { return mean_edge_; }
    /// Corners moved in the plane by untangle_small_folds (0 for a clean occlusal surface).
    std::size_t untangled_vertices() const { return untangled_vertices_; }

  private:
    struct Buckets {
        Eigen::Vector2d lo = Eigen::Vector2d::Zero();
        double cell = 1.0;
        int nx = 0, ny = 0;
        std::vector<std::uint32_t> start, items;
    };
    static Buckets make_buckets(const std::vector<Eigen::Vector2d>& xy,
                                const std::vector<std::array<std::uint32_t, 3>>& tris, double cell);
    static std::optional<Hit> locate_in(const Buckets& b, const std::vector<Eigen::Vector2d>& xy,
                                        const std::vector<double>& z,
                                        const std::vector<std::array<std::uint32_t, 3>>& tris,
                                        const Eigen::Vector2d& p);

    std::vector<std::array<std::uint32_t, 3>> triangles_;
    std::vector<std::array<std::int32_t, 3>> neighbours_;
    std::vector<Eigen::Vector2d> xy_;
    std::vector<double> z_;
    std::vector<std::uint32_t> tooth_vertex_, tooth_triangle_;
    Buckets buckets_;
    double mean_edge_ = 0.1;
    std::size_t untangled_vertices_ = 0;
    // The smoothing grid: heights of the top surface at nodes lo + (i, j)·h (filled outside).
    Eigen::Vector2d grid_lo_ = Eigen::Vector2d::Zero();
    double grid_h_ = 0.05;
    int grid_nx_ = 0, grid_ny_ = 0;
    std::vector<double> grid_z_;
};

}  // namespace crownprep::geo::prep_detail
