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
}

SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;
SurfaceDistance::~SurfaceDistance() = default;

double SurfaceDistance::signed_distance(const Eigen::Vector3d& p) const {
    if (mesh_.triangles.empty()) return std::numeric_limits<double>::infinity();
    // A copied vertex of the surface: distance 0 (a hash match confirmed by the coordinates).
    const auto key = position_key(p);
    for (auto it = std::lower_bound(vertex_keys_.begin(), vertex_keys_.end(),
                                    std::make_pair(key, std::uint32_t{0}));
         it != vertex_keys_.end() && it->first == key; ++it)
        if (mesh_.positions[it->second] == p) return 0.0;
    const KdNeighbor nn = vertices_->nearest(p);
    if (nn.distance_sq == 0.0) return 0.0;  // a copied vertex of the surface
    auto sign_at = [&](std::uint32_t tri, const Eigen::Vector3d& q, const Eigen::Vector3d& bary,
                       double d) {
        const auto& t = mesh_.triangles[tri];
        const Eigen::Vector3d n =
            bary[0] * normals_[t[0]] + bary[1] * normals_[t[1]] + bary[2] * normals_[t[2]];
        return (p - q).dot(n) < 0.0 ? -d : d;
    };
    // The fan of the nearest vertex.
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t best_tri = 0;
    Eigen::Vector3d best_q = Eigen::Vector3d::Zero(), best_bary = Eigen::Vector3d::Zero();
    for (std::uint32_t k = fan_offset_[nn.index]; k < fan_offset_[nn.index + 1]; ++k) {
        const auto& t = mesh_.triangles[fan_[k]];
        Eigen::Vector3d bary;
        const Eigen::Vector3d q = closest_point_on_triangle(
            p, mesh_.positions[t[0]], mesh_.positions[t[1]], mesh_.positions[t[2]], bary);
        const double d = (p - q).squaredNorm();
        if (d < best) {
            best = d;
            best_tri = fan_[k];
            best_q = q;
            best_bary = bary;
        }
    }
    best = std::sqrt(best);
    if (best >= far_mm && std::isfinite(best)) return sign_at(best_tri, best_q, best_bary, best);
    // Near the surface the closest face need not touch the nearest vertex: ask the BVH.
    const auto c = bvh_->closest_point(p);
    if (!c) return std::numeric_limits<double>::infinity();
    return sign_at(c->triangle, c->point, c->barycentric, c->distance);
}

std::vector<double> SurfaceDistance::signed_distances(const std::vector<Eigen::Vector3d>& points,
                                                      int threads) const {
    std::vector<double> d(points.size(), 0.0);
    auto work = [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) d[i] = signed_distance(points[i]);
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
