#include "geometry/prep/detail/pulp_distance.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "geometry/spatial/bvh.h"

namespace crownprep::geo::prep_detail {

PulpDistance::PulpDistance() = default;
PulpDistance::PulpDistance(PulpDistance&&) noexcept = default;
PulpDistance& PulpDistance::operator=(PulpDistance&&) noexcept = default;
PulpDistance::~PulpDistance() = default;

Result<PulpDistance> PulpDistance::build(const TriMesh& pulp, const AxisFrame& frame, double z_min,
                                         double reach_mm, double spacing_mm) {
    PulpDistance d;
    d.frame_ = frame;
    d.mesh_ = to_arrays(pulp);
    d.reach_ = reach_mm;
    d.h_ = spacing_mm;
    if (d.mesh_.triangles.empty())
        return make_error(ErrorCode::InvalidInput, "preparation: the pulp mesh is empty");
    for (const auto& p : d.mesh_.positions)
        if (!p.allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "preparation: the pulp mesh has non-finite coordinates");
    // Pseudonormals: angle-weighted at vertices, face sums at edges; the pulp must be closed.
    const std::size_t nf = d.mesh_.triangles.size();
    d.face_n_.resize(nf);
    d.vert_n_.assign(d.mesh_.positions.size(), Eigen::Vector3d::Zero());
    d.edge_n_.assign(nf,
                     {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    std::unordered_map<std::uint64_t, std::pair<std::uint32_t, int>> half;
    half.reserve(nf * 3);
    for (std::uint32_t f = 0; f < nf; ++f) {
        const auto& t = d.mesh_.triangles[f];
        const Eigen::Vector3d& a = d.mesh_.positions[t[0]];
        const Eigen::Vector3d& b = d.mesh_.positions[t[1]];
        const Eigen::Vector3d& c = d.mesh_.positions[t[2]];
        Eigen::Vector3d n = (b - a).cross(c - a);
        n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
        d.face_n_[f] = n;
        const std::array<Eigen::Vector3d, 3> p{a, b, c};
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3d e1 =
                p[static_cast<std::size_t>((k + 1) % 3)] - p[static_cast<std::size_t>(k)];
            const Eigen::Vector3d e2 =
                p[static_cast<std::size_t>((k + 2) % 3)] - p[static_cast<std::size_t>(k)];
            const double den = e1.norm() * e2.norm();
            const double ang = den > 0 ? std::acos(std::clamp(e1.dot(e2) / den, -1.0, 1.0)) : 0.0;
            d.vert_n_[t[static_cast<std::size_t>(k)]] += ang * n;
            half[(static_cast<std::uint64_t>(t[static_cast<std::size_t>(k)]) << 32) |
                 t[static_cast<std::size_t>((k + 1) % 3)]] = {f, k};
        }
    }
    for (std::uint32_t f = 0; f < nf; ++f) {
        const auto& t = d.mesh_.triangles[f];
        for (int k = 0; k < 3; ++k) {
            auto it = half.find(
                (static_cast<std::uint64_t>(t[static_cast<std::size_t>((k + 1) % 3)]) << 32) |
                t[static_cast<std::size_t>(k)]);
            if (it == half.end())
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the pulp mesh is not closed (face " + std::to_string(f) +
                        " has an open edge); the dentine thickness needs a closed pulp");
            d.edge_n_[f][static_cast<std::size_t>(k)] = d.face_n_[f] + d.face_n_[it->second.first];
        }
    }
    d.bvh_ = std::make_unique<TriangleBvh>(d.mesh_);

    // The grid over the pulp's box in the axis frame, padded by the reach.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    for (const auto& p : d.mesh_.positions) {
        const Eigen::Vector3d q = frame.to_local(p);
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
    }
    lo -= Eigen::Vector3d::Constant(reach_mm);
    hi += Eigen::Vector3d::Constant(reach_mm);
    lo.z() = std::max(lo.z(), z_min);
    if (!(hi.z() > lo.z())) hi.z() = lo.z() + spacing_mm;
    d.lo_ = lo;
    d.nx_ = static_cast<int>(std::ceil((hi.x() - lo.x()) / spacing_mm)) + 1;
    d.ny_ = static_cast<int>(std::ceil((hi.y() - lo.y()) / spacing_mm)) + 1;
    d.nz_ = static_cast<int>(std::ceil((hi.z() - lo.z()) / spacing_mm)) + 1;
    d.grid_.assign(static_cast<std::size_t>(d.nx_) * d.ny_ * d.nz_, static_cast<float>(reach_mm));
    for (int k = 0; k < d.nz_; ++k)
        for (int j = 0; j < d.ny_; ++j) {
            // The distance is 1-Lipschitz: after a node at |d|, the next ones along the row are at
            // least |d| - h·steps away, so far nodes need no query.
            double bound = -1.0, sign = 1.0;
            for (int i = 0; i < d.nx_; ++i) {
                bound -= spacing_mm;
                double v;
                if (bound >= reach_mm) {
                    v = sign * reach_mm;
                } else {
                    const Eigen::Vector3d q = lo + spacing_mm * Eigen::Vector3d(i, j, k);
                    v = d.exact(frame.to_world(q));
                    bound = std::abs(v);
                    sign = v < 0 ? -1.0 : 1.0;
                }
                d.grid_[(static_cast<std::size_t>(k) * d.ny_ + j) * d.nx_ + i] =
                    static_cast<float>(std::clamp(v, -reach_mm, reach_mm));
            }
        }
    return d;
}

double PulpDistance::exact(const Eigen::Vector3d& world) const {
    const auto cp = bvh_->closest_point(world);
    if (!cp) return reach_;
    const auto& w = cp->barycentric;
    const auto& t = mesh_.triangles[cp->triangle];
    Eigen::Vector3d n;
    constexpr double e = 1e-7;
    int at_vertex = -1, off_edge = -1;
    for (int k = 0; k < 3; ++k) {
        if (w[k] > 1.0 - e) at_vertex = k;
        if (w[k] < e) off_edge = k;
    }
    if (at_vertex >= 0)
        n = vert_n_[t[static_cast<std::size_t>(at_vertex)]];
    else if (off_edge >= 0)  // the edge opposite corner off_edge runs (off_edge+1, off_edge+2)
        n = edge_n_[cp->triangle][static_cast<std::size_t>((off_edge + 1) % 3)];
    else
        n = face_n_[cp->triangle];
    const double s = (world - cp->point).dot(n);
    return s < 0 ? -cp->distance : cp->distance;
}

double PulpDistance::approx(const Eigen::Vector3d& q) const {
    const Eigen::Vector3d g = (q - lo_) / h_;
    if (!(g.x() >= 0 && g.y() >= 0 && g.z() >= 0 && g.x() <= nx_ - 1 && g.y() <= ny_ - 1 &&
          g.z() <= nz_ - 1))
        return reach_;
    const int i = std::min(static_cast<int>(g.x()), nx_ - 2);
    const int j = std::min(static_cast<int>(g.y()), ny_ - 2);
    const int k = std::min(static_cast<int>(g.z()), nz_ - 2);
    const double u = g.x() - i, v = g.y() - j, w = g.z() - k;
    auto at = [&](int a, int b, int c) {
        return static_cast<double>(
            grid_[(static_cast<std::size_t>(k + c) * ny_ + (j + b)) * nx_ + (i + a)]);
    };
    const double c00 = at(0, 0, 0) * (1 - u) + at(1, 0, 0) * u;
    const double c10 = at(0, 1, 0) * (1 - u) + at(1, 1, 0) * u;
    const double c01 = at(0, 0, 1) * (1 - u) + at(1, 0, 1) * u;
    const double c11 = at(0, 1, 1) * (1 - u) + at(1, 1, 1) * u;
    return (c00 * (1 - v) + c10 * v) * (1 - w) + (c01 * (1 - v) + c11 * v) * w;
}

}  // namespace crownprep::geo::prep_detail
