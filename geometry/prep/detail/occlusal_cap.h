#pragma once
// Internal to geometry/prep: the occlusal cap, i.e. the (reduced) occlusal surface inside the
// occlusal boundary loop. The loop is inserted into a copy of the top surface's triangulation in
// the plane perpendicular to the axis (its points become vertices, its segments become edges by
// splitting the edges they cross), and the triangles inside it are kept. Every new vertex lies on
// a triangle of the original occlusal surface and keeps its barycentric weights there, so the cap
// is exactly that surface (shifted), cut along the loop: no resampling error.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/prep/detail/occlusal_field.h"

namespace crownprep::geo::prep_detail {

/// Where a cap vertex lies on the original occlusal surface.
struct CapSource {
    std::int32_t top_vertex = -1;  ///< a vertex of the top surface, or -1:
    std::uint32_t triangle = 0;    ///< a point of this top triangle with these weights
    Eigen::Vector3d bary = Eigen::Vector3d::Zero();
};

struct CapLoopPoint {
    std::uint32_t vertex = 0;  ///< cap vertex id
    double param = 0.0;        ///< position along the loop (the input point k has param k)
};

struct OcclusalCap {
    std::vector<CapSource> vertices;                      ///< cap vertices used by `triangles`
    std::vector<std::array<std::uint32_t, 3>> triangles;  ///< into `vertices`, CCW seen from +z
    std::vector<CapLoopPoint> boundary;  ///< the loop as inserted: input points and crossings, CCW
};

/// Clips the top surface by the closed polygon `loop` (#P points in the plane, counter-clockwise,
/// star-shaped about the origin, every point on the top surface at `hits[k]`).
/// Points within `snap_mm` of an existing vertex or edge are moved onto it (the loop then passes
/// through that vertex; its point moves by less than snap_mm).
/// Errors: InvalidInput (the loop leaves the top surface: the occlusal surface is not seen from
/// above there), Internal (the insertion walk failed).
[[nodiscard]] Result<OcclusalCap> clip_occlusal_surface(const OcclusalField& field,
                                                        const std::vector<Eigen::Vector2d>& loop,
                                                        const std::vector<OcclusalField::Hit>& hits,
                                                        double snap_mm = 1e-8);

}  // namespace crownprep::geo::prep_detail
