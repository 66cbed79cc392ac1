#include "geometry/evaluate/surface_distance.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "geometry/registration/vertex_normals.h"
#include "geometry/spatial/bvh.h"
#include "geometry/spatial/kd_tree.h"

namespace crownprep::geo {
namespace {

std::uint64_t position_key(const Eigen::Vector3d& p) {
    std::uint64_t h = 1469598103934665603ull;
    for (int k = 0; k < 3; ++k) {
        std::uint64_t bits = 0;
        const double v = p[k] == 0.0 ? 0.0 : p[k];  // +0 and −0 alike
        std::memcpy(&bits, &v, sizeof bits);
        h = (h ^ bits) * 1099511628211ull;
        h ^= h >> 29;
    }
    return h;
}

}  // namespace

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d& bary) {
    // Voronoi regions of the corners, then the edges, then the interior.
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) {
        bary = {1, 0, 0};
        return a;
    }
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) {
        bary = {0, 1, 0};
        return b;
    }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        const double v = d1 / (d1 - d3);
        bary = {1 - v, v, 0};
        return a + v * ab;
    }
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) {
        bary = {0, 0, 1};
        return c;
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        const double w = d2 / (d2 - d6);
        bary = {1 - w, 0, w};
        return a + w * ac;
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        bary = {0, 1 - w, w};
        return b + w * (c - b);
    }
    const double denom = 1.0 / (va + vb + vc);
    const double v = vb * denom, w = vc * denom;
    if (!std::isfinite(v) || !std::isfinite(w)) {  // degenerate triangle: its nearest corner
        const double da = (p - a).squaredNorm(), db = (p - b).squaredNorm(),
                     dc = (p - c).squaredNorm();
        bary = da <= db && da <= dc ? Eigen::Vector3d(1, 0, 0)
               : db <= dc           ? Eigen::Vector3d(0, 1, 0)
                                    : Eigen::Vector3d(0, 0, 1);
        return bary.x() * a + bary.y() * b + bary.z() * c;
    }
    bary = {1 - v - w, v, w};
    return a + v * ab + w * ac;
}

SurfaceDistance::SurfaceDistance(MeshArrays surface) : mesh_(std::move(surface)) {
    bvh_ = std::make_unique<TriangleBvh>(mesh_);
    vertices_ = std::make_unique<KdTree>(mesh_.positions);
    normals_ = area_weighted_vertex_normals(mesh_.positions, mesh_.triangles);
    const std::size_t nv = mesh_.positions.size();
    fan_offset_.assign(nv + 1, 0);
    for (const auto& t : mesh_.triangles)
        for (auto v : t) ++fan_offset_[v + 1];
    for (std::size_t i = 0; i < nv; ++i) fan_offset_[i + 1] += fan_offset_[i];
    fan_.resize(fan_offset_.back());
    vertex_keys_.reserve(nv);
    for (std::uint32_t v = 0; v < nv; ++v)
        vertex_keys_.push_back({position_key(mesh_.positions[v]), v});
    std::sort(vertex_keys_.begin(), vertex_keys_.end());
    std::vector<std::uint32_t> fill(fan_offset_.begin(), fan_offset_.end() - 1);
    for (std::uint32_t f = 0; f < mesh_.triangles.size(); ++f)
        for (auto v : mesh_.triangles[f]) fan_[fill[v]++] = f;
    build_grid();
}

void SurfaceDistance::build_grid() {
    if (mesh_.triangles.empty()) return;
    BoundingBox box;
    for (const auto& p : mesh_.positions) box.extend(p);
    const double pad = far_mm + 0.5;
    const Eigen::Vector3d size = box.size() + Eigen::Vector3d::Constant(2.0 * pad);
    constexpr double kMaxCells = 8e6;
    cell_ = std::max(0.15, std::cbrt(size.prod() / kMaxCells));
    grid_origin_ = box.min - Eigen::Vector3d::Constant(pad);
    nx_ = static_cast<int>(std::ceil(size.x() / cell_)) + 1;
    ny_ = static_cast<int>(std::ceil(size.y() / cell_)) + 1;
    nz_ = static_cast<int>(std::ceil(size.z() / cell_)) + 1;
    grid_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, kUnknown);
    auto index = [&](int x, int y, int z) {
        return (static_cast<std::size_t>(z) * ny_ + y) * nx_ + x;
    };
    // The band: every cell whose centre lies within far_mm + half a cell diagonal of a triangle's
    // box (conservative: a point in an unmarked cell is farther than far_mm from every triangle).
    const double reach = far_mm + 0.5 * std::sqrt(3.0) * cell_;
    for (const auto& t : mesh_.triangles) {
        Eigen::Vector3d lo = mesh_.positions[t[0]], hi = lo;
        for (int c = 1; c < 3; ++c) {
            lo = lo.cwiseMin(mesh_.positions[t[c]]);
            hi = hi.cwiseMax(mesh_.positions[t[c]]);
        }
        const Eigen::Vector3d a = (lo - Eigen::Vector3d::Constant(reach) - grid_origin_) / cell_;
        const Eigen::Vector3d b = (hi + Eigen::Vector3d::Constant(reach) - grid_origin_) / cell_;
        const int x0 = std::max(0, static_cast<int>(std::ceil(a.x() - 0.5))),
                  x1 = std::min(nx_ - 1, static_cast<int>(std::floor(b.x() - 0.5)));
        const int y0 = std::max(0, static_cast<int>(std::ceil(a.y() - 0.5))),
                  y1 = std::min(ny_ - 1, static_cast<int>(std::floor(b.y() - 0.5)));
        const int z0 = std::max(0, static_cast<int>(std::ceil(a.z() - 0.5))),
                  z1 = std::min(nz_ - 1, static_cast<int>(std::floor(b.z() - 0.5)));
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) grid_[index(x, y, z)] = kBand;
    }
    // Outside: flood from the grid's border through cells off the band; the rest is inside.
    std::vector<std::size_t> stack;
    auto push = [&](int x, int y, int z) {
        const std::size_t i = index(x, y, z);
        if (grid_[i] != kUnknown) return;
        grid_[i] = kOutside;
        stack.push_back(i);
    };
    for (int z = 0; z < nz_; ++z)
        for (int y = 0; y < ny_; ++y)
            for (int x = 0; x < nx_; ++x)
                if (x == 0 || y == 0 || z == 0 || x == nx_ - 1 || y == ny_ - 1 || z == nz_ - 1)
                    push(x, y, z);
    while (!stack.empty()) {
        const std::size_t i = stack.back();
        stack.pop_back();
        const int x = static_cast<int>(i % nx_), y = static_cast<int>((i / nx_) % ny_),
                  z = static_cast<int>(i / (static_cast<std::size_t>(nx_) * ny_));
        if (x > 0) push(x - 1, y, z);
        if (x + 1 < nx_) push(x + 1, y, z);
        if (y > 0) push(x, y - 1, z);
        if (y + 1 < ny_) push(x, y + 1, z);
        if (z > 0) push(x, y, z - 1);
        if (z + 1 < nz_) push(x, y, z + 1);
    }
    for (auto& c : grid_)
        if (c == kUnknown) c = kInside;
}

SurfaceDistance::Cell SurfaceDistance::cell_of(const Eigen::Vector3d& p) const {
    if (grid_.empty()) return kBand;
    const Eigen::Vector3d g = (p - grid_origin_) / cell_;
    const int x = static_cast<int>(std::floor(g.x())), y = static_cast<int>(std::floor(g.y())),
              z = static_cast<int>(std::floor(g.z()));
    if (x < 0 || y < 0 || z < 0 || x >= nx_ || y >= ny_ || z >= nz_) return kOutside;
    return static_cast<Cell>(grid_[(static_cast<std::size_t>(z) * ny_ + y) * nx_ + x]);
}

SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;
SurfaceDistance::~SurfaceDistance() = default;

double SurfaceDistance::signed_distance(const Eigen::Vector3d& p, bool exact_far) const {
    if (mesh_.triangles.empty()) return std::numeric_limits<double>::infinity();
    // A copied vertex of the surface: distance 0 (a hash match confirmed by the coordinates).
    const auto key = position_key(p);
    for (auto it = std::lower_bound(vertex_keys_.begin(), vertex_keys_.end(),
                                    std::make_pair(key, std::uint32_t{0}));
         it != vertex_keys_.end() && it->first == key; ++it)
        if (mesh_.positions[it->second] == p) return 0.0;
    const Cell cell = cell_of(p);
    if (cell == kBand) {
        // Near the surface: exact, with the sign from the interpolated vertex normals.
        const auto c = bvh_->closest_point(p);
        if (!c) return std::numeric_limits<double>::infinity();
        const auto& t = mesh_.triangles[c->triangle];
        const Eigen::Vector3d n = c->barycentric[0] * normals_[t[0]] +
                                  c->barycentric[1] * normals_[t[1]] +
                                  c->barycentric[2] * normals_[t[2]];
        return (p - c->point).dot(n) < 0.0 ? -c->distance : c->distance;
    }
    const double sign = cell == kInside ? -1.0 : 1.0;
    if (!exact_far) return sign * far_mm;
    // Far from it: the fan of the nearest vertex holds the closest point (away from the medial
    // axis), and the voxel grid knows the side.
    const KdNeighbor nn = vertices_->nearest(p);
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t k = fan_offset_[nn.index]; k < fan_offset_[nn.index + 1]; ++k) {
        const auto& t = mesh_.triangles[fan_[k]];
        Eigen::Vector3d bary;
        const Eigen::Vector3d q = closest_point_on_triangle(
            p, mesh_.positions[t[0]], mesh_.positions[t[1]], mesh_.positions[t[2]], bary);
        best = std::min(best, (p - q).squaredNorm());
    }
    return sign * std::max(far_mm, std::sqrt(best));
}

std::vector<double> SurfaceDistance::signed_distances(const std::vector<Eigen::Vector3d>& points,
                                                      int threads, bool exact_far) const {
    std::vector<double> d(points.size(), 0.0);
    auto work = [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) d[i] = signed_distance(points[i], exact_far);
    };
    threads = std::max(1, threads);
    if (threads == 1 || d.size() < 2000) {
        work(0, d.size());
        return d;
    }
    std::vector<std::thread> pool;
    const std::size_t chunk = (d.size() + threads - 1) / threads;
    for (int t = 0; t < threads; ++t) {
        const std::size_t b = std::min(d.size(), t * chunk), e = std::min(d.size(), b + chunk);
        pool.emplace_back(work, b, e);
    }
    for (auto& th : pool) th.join();
    return d;
}

}  // namespace crownprep::geo
