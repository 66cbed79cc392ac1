#include "geometry/geodesic/heat_geodesics.h"

#include "geometry/mesh_ops/cotangent.h"

#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <thread>

#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

HeatGeodesics::HeatGeodesics() = default;
HeatGeodesics::HeatGeodesics(HeatGeodesics&&) noexcept = default;
HeatGeodesics& HeatGeodesics::operator=(HeatGeodesics&&) noexcept = default;
HeatGeodesics::~HeatGeodesics() = default;

namespace {

int find_root(std::vector<int>& parent, int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
        parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
        i = parent[static_cast<std::size_t>(i)];
    }
    return i;
}

}  // namespace

Result<HeatGeodesics> HeatGeodesics::create(const TriMesh& mesh, const HeatOptions& options) {
    return create(to_arrays(mesh), options);
}

Result<HeatGeodesics> HeatGeodesics::create(const MeshArrays& m, const HeatOptions& options) {
    const auto nv = static_cast<Eigen::Index>(m.num_vertices());
    if (nv == 0 || m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "HeatGeodesics: the mesh is empty");
    if (!(options.time_factor > 0.0) || !std::isfinite(options.time_factor))
        return make_error(ErrorCode::InvalidInput, "HeatGeodesics: time_factor must be > 0");
    for (Eigen::Index i = 0; i < nv; ++i)
        if (!m.positions[static_cast<std::size_t>(i)].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "HeatGeodesics: vertex " + std::to_string(i) + " is not finite");

    HeatGeodesics g;
    g.options_ = options;
    g.positions_ = m.positions;
    g.triangles_.reserve(m.num_triangles());
    std::vector<Eigen::Triplet<double>> lt;
    lt.reserve(m.num_triangles() * 12);
    g.mass_.setZero(nv);
    double edge_sum = 0.0;
    std::size_t edge_count = 0;
    std::vector<int> parent(static_cast<std::size_t>(nv));
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& t : m.triangles) {
        if (t[0] >= nv || t[1] >= nv || t[2] >= nv)
            return make_error(ErrorCode::InvalidInput, "HeatGeodesics: a triangle index is out of range");
        const Eigen::Vector3d& a = m.positions[t[0]];
        const Eigen::Vector3d& b = m.positions[t[1]];
        const Eigen::Vector3d& c = m.positions[t[2]];
        const double dbl_area = (b - a).cross(c - a).norm();
        if (!(dbl_area > 1e-300)) continue;  // degenerate: contributes nothing
        g.triangles_.push_back(t);
        for (int k = 0; k < 3; ++k) {
            const int i = static_cast<int>(t[k]), j = static_cast<int>(t[(k + 1) % 3]),
                      l = static_cast<int>(t[(k + 2) % 3]);
            const Eigen::Vector3d& pi = m.positions[static_cast<std::size_t>(i)];
            const Eigen::Vector3d u = m.positions[static_cast<std::size_t>(j)] - pi;
            // ½ cot of the angle at i weighs edge (j, l).
            add_edge_weight(lt, j, l, half_cotangent(pi, m.positions[static_cast<std::size_t>(j)], m.positions[static_cast<std::size_t>(l)]));
            g.mass_[i] += dbl_area / 6.0;
            edge_sum += u.norm();
            ++edge_count;
            const int ri = find_root(parent, i), rj = find_root(parent, j);
            if (ri != rj) parent[static_cast<std::size_t>(ri)] = rj;
        }
    }
    if (g.triangles_.empty())
        return make_error(ErrorCode::InvalidInput, "HeatGeodesics: every triangle is degenerate");
    g.bvh_ = std::make_unique<TriangleBvh>(MeshArrays{g.positions_, g.triangles_});
    g.h_ = edge_sum / static_cast<double>(edge_count);
    g.t_ = options.time_factor * g.h_ * g.h_;
    g.component_.resize(static_cast<std::size_t>(nv));
    for (Eigen::Index i = 0; i < nv; ++i) g.component_[static_cast<std::size_t>(i)] = find_root(parent, static_cast<int>(i));
    // Isolated vertices get a tiny mass so the operators stay non-singular.
    const double min_mass = 1e-12 * g.h_ * g.h_;
    for (Eigen::Index i = 0; i < nv; ++i) g.mass_[i] = std::max(g.mass_[i], min_mass);

    // Boundary: a directed edge without its twin.
    g.boundary_.assign(static_cast<std::size_t>(nv), 0);
    {
        std::vector<std::pair<std::uint64_t, int>> keys;
        keys.reserve(g.triangles_.size() * 3);
        for (const auto& t : g.triangles_)
            for (int k = 0; k < 3; ++k) {
                const std::uint64_t a = t[k], b = t[(k + 1) % 3];
                keys.emplace_back(std::min(a, b) << 32 | std::max(a, b), 1);
            }
        std::sort(keys.begin(), keys.end());
        for (std::size_t i = 0; i < keys.size();) {
            std::size_t j = i;
            while (j < keys.size() && keys[j].first == keys[i].first) ++j;
            if (j - i == 1) {
                g.boundary_[keys[i].first >> 32] = 1;
                g.boundary_[keys[i].first & 0xffffffffu] = 1;
                g.has_boundary_ = true;
            }
            i = j;
        }
    }

    Eigen::SparseMatrix<double> L(nv, nv);
    L.setFromTriplets(lt.begin(), lt.end());
    Eigen::SparseMatrix<double> M(nv, nv);
    {
        std::vector<Eigen::Triplet<double>> mt;
        mt.reserve(static_cast<std::size_t>(nv));
        for (Eigen::Index i = 0; i < nv; ++i) mt.emplace_back(i, i, g.mass_[i]);
        M.setFromTriplets(mt.begin(), mt.end());
    }
    // ε·M regularises the singular L (constants in its kernel); the divergence sums to zero per
    // component, so the shift it causes is removed by the per-component offset.
    const double eps = 1e-8 / (g.h_ * g.h_);
    const Eigen::SparseMatrix<double> A = M + g.t_ * L;
    const Eigen::SparseMatrix<double> P = L + eps * M;

    g.heat_ = std::make_unique<Solver>();
    g.poisson_ = std::make_unique<Solver>();
    const bool dirichlet = options.boundary == HeatBoundary::Averaged && g.has_boundary_;
    Eigen::SparseMatrix<double> AD;
    if (dirichlet) {
        AD = A;
        for (int k = 0; k < AD.outerSize(); ++k)
            for (Eigen::SparseMatrix<double>::InnerIterator it(AD, k); it; ++it) {
                const bool bi = g.boundary_[static_cast<std::size_t>(it.row())] != 0;
                const bool bj = g.boundary_[static_cast<std::size_t>(it.col())] != 0;
                if (bi || bj) it.valueRef() = it.row() == it.col() ? 1.0 : 0.0;
            }
        g.heat_dirichlet_ = std::make_unique<Solver>();
    }
    auto factor_heat = [&] {
        g.heat_->compute(A);
        if (dirichlet) g.heat_dirichlet_->compute(AD);
    };
    auto factor_poisson = [&] { g.poisson_->compute(P); };
    if (options.parallel_factorisation) {
        std::thread worker(factor_poisson);
        factor_heat();
        worker.join();
    } else {
        factor_heat();
        factor_poisson();
    }
    if (g.heat_->info() != Eigen::Success || g.poisson_->info() != Eigen::Success ||
        (dirichlet && g.heat_dirichlet_->info() != Eigen::Success))
        return make_error(ErrorCode::SolverFailed,
                          "HeatGeodesics: the sparse Cholesky factorisation failed (degenerate mesh? try "
                          "removing degenerate triangles)");
    return g;
}

Result<Eigen::VectorXd> HeatGeodesics::solve(const Eigen::VectorXd& u0, const std::vector<char>& is_source,
                                             const PointSource* point_weights) const {
    auto point_value = [&](const Eigen::VectorXd& f) {
        double v = 0.0;
        for (int k = 0; k < 3; ++k) v += point_weights->weight[k] * f[point_weights->vertex[k]];
        return v;
    };
    const auto nv = static_cast<Eigen::Index>(positions_.size());
    Eigen::VectorXd u = heat_->solve(u0);
    if (heat_->info() != Eigen::Success)
        return make_error(ErrorCode::SolverFailed, "HeatGeodesics: heat solve failed");
    if (heat_dirichlet_) {
        Eigen::VectorXd b = u0;
        for (Eigen::Index i = 0; i < nv; ++i)
            if (boundary_[static_cast<std::size_t>(i)]) b[i] = 0.0;
        u = 0.5 * (u + heat_dirichlet_->solve(b));
    }
    // Normalised negative gradient per face, accumulated into the divergence per vertex.
    Eigen::VectorXd div = Eigen::VectorXd::Zero(nv);
    for (const auto& t : triangles_) {
        const Eigen::Vector3d& p0 = positions_[t[0]];
        const Eigen::Vector3d& p1 = positions_[t[1]];
        const Eigen::Vector3d& p2 = positions_[t[2]];
        const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
        const double dbl_area = n.norm();
        const Eigen::Vector3d nu = n / dbl_area;
        Eigen::Vector3d grad = u[t[0]] * nu.cross(p2 - p1) + u[t[1]] * nu.cross(p0 - p2) +
                               u[t[2]] * nu.cross(p1 - p0);
        const double gl = grad.norm();
        if (!(gl > 0.0)) continue;
        const Eigen::Vector3d X = -grad / gl;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t i = t[k], j = t[(k + 1) % 3], l = t[(k + 2) % 3];
            const Eigen::Vector3d e1 = positions_[j] - positions_[i];
            const Eigen::Vector3d e2 = positions_[l] - positions_[i];
            const Eigen::Vector3d e3 = positions_[l] - positions_[j];
            // cot at l (opposite e1) and at j (opposite e2)
            const double cot_l = (-e2).dot(-e3) / dbl_area;
            const double cot_j = (-e1).dot(e3) / dbl_area;
            div[i] += 0.5 * (cot_l * e1.dot(X) + cot_j * e2.dot(X));
        }
    }
    Eigen::VectorXd phi = poisson_->solve(-div);
    if (poisson_->info() != Eigen::Success)
        return make_error(ErrorCode::SolverFailed, "HeatGeodesics: Poisson solve failed");
    // Per component: shift so the sources sit at 0 (or the value `source_offset` at the point);
    // source-free components are unreachable.
    std::vector<double> offset(positions_.size(), std::numeric_limits<double>::infinity());
    for (Eigen::Index i = 0; i < nv; ++i)
        if (is_source[static_cast<std::size_t>(i)]) {
            double& o = offset[static_cast<std::size_t>(component_[static_cast<std::size_t>(i)])];
            o = std::min(o, point_weights ? point_value(phi) : phi[i]);
        }
    for (Eigen::Index i = 0; i < nv; ++i) {
        const double o = offset[static_cast<std::size_t>(component_[static_cast<std::size_t>(i)])];
        phi[i] = std::isinf(o) ? std::numeric_limits<double>::infinity() : std::max(0.0, phi[i] - o);
    }
    return phi;
}

Result<Eigen::VectorXd> HeatGeodesics::distance_from(const std::vector<int>& sources) const {
    if (sources.empty()) return make_error(ErrorCode::InvalidInput, "HeatGeodesics: no source vertex given");
    const auto nv = static_cast<Eigen::Index>(positions_.size());
    Eigen::VectorXd u0 = Eigen::VectorXd::Zero(nv);
    std::vector<char> is_source(positions_.size(), 0);
    for (int s : sources) {
        if (s < 0 || s >= nv)
            return make_error(ErrorCode::InvalidInput, "HeatGeodesics: source vertex " + std::to_string(s) +
                                                           " is out of range (the mesh has " +
                                                           std::to_string(nv) + " vertices)");
        u0[s] = 1.0;
        is_source[static_cast<std::size_t>(s)] = 1;
    }
    return solve(u0, is_source);
}

Result<Eigen::VectorXd> HeatGeodesics::distance_from_point(const Eigen::Vector3d& p) const {
    if (!p.allFinite()) return make_error(ErrorCode::InvalidInput, "HeatGeodesics: the source point is not finite");
    auto cp = bvh_->closest_point(p);
    if (!cp || cp->distance > 2.0)
        return make_error(ErrorCode::InvalidInput,
                          "HeatGeodesics: the source point is " + (cp ? std::to_string(cp->distance) : std::string("?")) +
                              " mm from the surface (at most 2 mm); pick a point on the mesh");
    const auto& t = triangles_[cp->triangle];
    Eigen::VectorXd u0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(positions_.size()));
    PointSource ps;
    for (int k = 0; k < 3; ++k) {
        u0[t[k]] += cp->barycentric[k];
        ps.vertex[k] = static_cast<int>(t[k]);
        ps.weight[k] = cp->barycentric[k];
    }
    std::vector<char> is_source(positions_.size(), 0);
    is_source[t[0]] = 1;
    return solve(u0, is_source, &ps);
}

Result<Eigen::VectorXd> heat_geodesic_distance(const TriMesh& mesh, const std::vector<int>& sources,
                                               const HeatOptions& options) {
    auto g = HeatGeodesics::create(mesh, options);
    if (!g) return g.error();
    return g->distance_from(sources);
}

}  // namespace crownprep::geo
