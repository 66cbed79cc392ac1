#pragma once
// Which columns of a regular grid cross a triangle, and at what height: the scan conversion that
// the voxelizer (ray parity along k) and the laser's dexel model (columns along the beam) share.
//
// Coordinates are continuous grid coordinates: column (i, j) is the line x = i, y = j, and z is
// the height along it. A column through the interior of the triangle's projection is hit once.
// A column exactly on an edge or a vertex is counted by exactly one of the triangles that share
// it: the edge function is evaluated with the endpoints in a canonical order (so two triangles
// sharing an edge get exactly opposite values) and a tie-break rule assigns an edge to one side.
// So on a closed mesh every column crosses the surface an even number of times, vertices and
// edges on column lines included, and parity gives the inside.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>

namespace crownprep::geo {

namespace triangle_columns_detail {

/// Edge function of p against a→b with the endpoints in a canonical order.
inline double edge_fn(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& p) {
    const bool forward = a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    if (forward) return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
    return -((a.x() - b.x()) * (p.y() - b.y()) - (a.y() - b.y()) * (p.x() - b.x()));
}

/// For p exactly on an edge: exactly one of a→b and b→a owns it.
inline bool owns_edge(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return b.y() < a.y() || (b.y() == a.y() && b.x() > a.x());
}

inline bool covers(double e, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return e > 0 || (e == 0 && owns_edge(a, b));
}

}  // namespace triangle_columns_detail

/// Calls hit(i, j, z) for every column (i, j), 0 <= i < ni, 0 <= j < nj, that crosses the
/// triangle ABC (grid coordinates, see above), with z the triangle's height there (barycentric
/// interpolation of A.z, B.z, C.z). Triangles seen edge-on (zero projected area) or with
/// non-finite corners hit nothing. The winding does not matter. Cost: the triangle's bounding
/// box in columns.
template <class Hit>
void for_each_triangle_column(const Eigen::Vector3d& A, Eigen::Vector3d B, Eigen::Vector3d C,
                              int ni, int nj, Hit&& hit) {
    using namespace triangle_columns_detail;
    Eigen::Vector2d a = A.head<2>(), b = B.head<2>(), c = C.head<2>();
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0 || !std::isfinite(area)) return;  // edge-on: no column crosses its interior
    if (area < 0) {
        std::swap(b, c);
        std::swap(B, C);
    }
    const double lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
    const double lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
    const int i0 = std::max(0, int(std::ceil(std::max(lo_x, -1.0))));
    const int i1 = std::min(ni - 1, int(std::floor(std::min(hi_x, double(ni)))));
    const int j0 = std::max(0, int(std::ceil(std::max(lo_y, -1.0))));
    const int j1 = std::min(nj - 1, int(std::floor(std::min(hi_y, double(nj)))));
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
            const Eigen::Vector2d p(i, j);
            const double w0 = edge_fn(b, c, p), w1 = edge_fn(c, a, p), w2 = edge_fn(a, b, p);
            if (!covers(w0, b, c) || !covers(w1, c, a) || !covers(w2, a, b)) continue;
            const double sum = w0 + w1 + w2;
            if (!(sum > 0)) continue;
            hit(i, j, (w0 * A.z() + w1 * B.z() + w2 * C.z()) / sum);
        }
}

}  // namespace crownprep::geo
