#include "geometry/margin/polyline_on_surface.h"

#include <algorithm>
#include <cmath>

namespace crownprep::geo {

double closed_polyline_length(const std::vector<Eigen::Vector3d>& loop) {
    double len = 0.0;
    for (std::size_t i = 0; i < loop.size(); ++i) len += (loop[(i + 1) % loop.size()] - loop[i]).norm();
    return len;
}

std::vector<Eigen::Vector3d> resample_closed(const std::vector<Eigen::Vector3d>& loop, double spacing_mm) {
    const std::size_t n = loop.size();
    if (n < 2 || !(spacing_mm > 0.0)) return loop;
    std::vector<double> cum(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) cum[i + 1] = cum[i] + (loop[(i + 1) % n] - loop[i]).norm();
    const double total = cum[n];
    if (!(total > 0.0)) return loop;
    const auto count = static_cast<std::size_t>(std::max(3.0, std::round(total / spacing_mm)));
    const double step = total / static_cast<double>(count);
    std::vector<Eigen::Vector3d> out;
    out.reserve(count);
    std::size_t seg = 0;
    for (std::size_t k = 0; k < count; ++k) {
        const double s = static_cast<double>(k) * step;
        while (seg + 1 < n && cum[seg + 1] < s) ++seg;
        const double len = cum[seg + 1] - cum[seg];
        const double a = len > 0.0 ? (s - cum[seg]) / len : 0.0;
        out.push_back((1.0 - a) * loop[seg] + a * loop[(seg + 1) % n]);
    }
    return out;
}

void project_on_surface(std::vector<Eigen::Vector3d>& loop, const TriangleBvh& surface) {
    for (auto& p : loop)
        if (auto cp = surface.closest_point(p)) p = cp->point;
}

void smooth_on_surface(std::vector<Eigen::Vector3d>& loop, const TriangleBvh& surface, int iterations,
                       double lambda) {
    const std::size_t n = loop.size();
    if (n < 3) return;
    std::vector<Eigen::Vector3d> next(n);
    for (int it = 0; it < iterations; ++it) {
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d& a = loop[(i + n - 1) % n];
            const Eigen::Vector3d& b = loop[(i + 1) % n];
            next[i] = loop[i] + lambda * (0.5 * (a + b) - loop[i]);
        }
        loop.swap(next);
        project_on_surface(loop, surface);
    }
}

Eigen::Vector3d closed_polyline_vector_area(const std::vector<Eigen::Vector3d>& loop) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : loop) c += p;
    if (loop.empty()) return c;
    c /= static_cast<double>(loop.size());
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < loop.size(); ++i)
        a += 0.5 * (loop[i] - c).cross(loop[(i + 1) % loop.size()] - c);
    return a;
}

bool closed_polyline_self_crosses(const std::vector<Eigen::Vector3d>& loop, int* first, int* second) {
    const std::size_t n = loop.size();
    if (n < 4) return false;
    Eigen::Vector3d nrm = closed_polyline_vector_area(loop);
    if (!(nrm.norm() > 0.0)) return true;  // a degenerate loop (all on a line) folds onto itself
    nrm.normalize();
    const Eigen::Vector3d u = nrm.unitOrthogonal();
    const Eigen::Vector3d v = nrm.cross(u);
    std::vector<Eigen::Vector2d> q(n);
    for (std::size_t i = 0; i < n; ++i) q[i] = {loop[i].dot(u), loop[i].dot(v)};
    auto orient = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
        return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    };
    // Bounding boxes first: O(n²) but cheap for margin-sized loops (a few hundred points).
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d& a = q[i];
        const Eigen::Vector2d& b = q[(i + 1) % n];
        for (std::size_t j = i + 2; j < n; ++j) {
            if (i == 0 && j == n - 1) continue;  // adjacent through the closing segment
            const Eigen::Vector2d& c = q[j];
            const Eigen::Vector2d& d = q[(j + 1) % n];
            if (std::max(a.x(), b.x()) < std::min(c.x(), d.x()) || std::max(c.x(), d.x()) < std::min(a.x(), b.x()) ||
                std::max(a.y(), b.y()) < std::min(c.y(), d.y()) || std::max(c.y(), d.y()) < std::min(a.y(), b.y()))
                continue;
            const double o1 = orient(a, b, c), o2 = orient(a, b, d);
            const double o3 = orient(c, d, a), o4 = orient(c, d, b);
            if (((o1 > 0) != (o2 > 0)) && ((o3 > 0) != (o4 > 0)) && o1 != 0 && o2 != 0 && o3 != 0 && o4 != 0) {
                if (first) *first = static_cast<int>(i);
                if (second) *second = static_cast<int>(j);
                return true;
            }
        }
    }
    return false;
}

}  // namespace crownprep::geo
