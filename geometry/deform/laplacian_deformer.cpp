#include "geometry/deform/laplacian_deformer.h"

#include "geometry/mesh_ops/cotangent.h"

#include <Eigen/CholmodSupport>

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/registration/vertex_normals.h"

namespace crownprep::geo {

struct LaplacianDeformer::Impl {
    std::vector<int> constrained, fixed;
    Eigen::MatrixX3d rest;
    Eigen::SparseMatrix<double> L;
    std::vector<int> unknown_of_vertex;  // -1 for fixed vertices
    std::vector<int> vertex_of_unknown;
    std::vector<int> unknown_of_constraint;
    double w2 = 100.0;
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> solver;
    int factorizations = 0;
    mutable int solves = 0;
};

LaplacianDeformer::LaplacianDeformer() : impl_(std::make_unique<Impl>()) {}
LaplacianDeformer::LaplacianDeformer(LaplacianDeformer&&) noexcept = default;
LaplacianDeformer& LaplacianDeformer::operator=(LaplacianDeformer&&) noexcept = default;
LaplacianDeformer::~LaplacianDeformer() = default;

const std::vector<int>& LaplacianDeformer::constrained_vertices() const { return impl_->constrained; }
const std::vector<int>& LaplacianDeformer::fixed_vertices() const { return impl_->fixed; }
const Eigen::MatrixX3d& LaplacianDeformer::rest_positions() const { return impl_->rest; }
const Eigen::SparseMatrix<double>& LaplacianDeformer::laplacian() const { return impl_->L; }
int LaplacianDeformer::factorizations() const { return impl_->factorizations; }
int LaplacianDeformer::solves() const { return impl_->solves; }

Result<Eigen::SparseMatrix<double>> mesh_laplacian(const TriMesh& mesh, LaplacianWeights weights) {
    if (mesh.n_vertices() == 0) return make_error(ErrorCode::InvalidInput, "mesh is empty");
    const MeshArrays a = handle_indexed_arrays(mesh);
    for (std::size_t i = 0; i < a.positions.size(); ++i)
        if (!a.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput, "vertex " + std::to_string(i) + " is not finite");
    const auto n = static_cast<Eigen::Index>(a.positions.size());
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(a.triangles.size() * 12);
    for (const auto& t : a.triangles) {
        const Eigen::Vector3d& p0 = a.positions[t[0]];
        const Eigen::Vector3d& p1 = a.positions[t[1]];
        const Eigen::Vector3d& p2 = a.positions[t[2]];
        const double area2 = (p1 - p0).cross(p2 - p0).norm();
        const double scale2 = std::max({(p1 - p0).squaredNorm(), (p2 - p1).squaredNorm(), (p0 - p2).squaredNorm()});
        const bool degenerate = !(area2 > 1e-10 * scale2);
        for (int k = 0; k < 3; ++k) {
            // corner k is opposite the edge (k+1, k+2)
            const std::uint32_t i = t[static_cast<std::size_t>((k + 1) % 3)], j = t[static_cast<std::size_t>((k + 2) % 3)];
            double w = 0.5;
            if (weights == LaplacianWeights::Cotangent && !degenerate) {
                w = std::clamp(half_cotangent(a.positions[t[static_cast<std::size_t>(k)]], a.positions[i], a.positions[j]),
                               0.0, 0.5e4);
            }
            add_edge_weight(trip, static_cast<int>(i), static_cast<int>(j), std::max(w, 0.5e-6));
        }
    }
    Eigen::SparseMatrix<double> L(n, n);
    L.setFromTriplets(trip.begin(), trip.end());
    if (weights == LaplacianWeights::Uniform) {
        // interior edges were added once per incident face: make every edge weigh 1
        for (Eigen::Index k = 0; k < L.outerSize(); ++k)
            for (Eigen::SparseMatrix<double>::InnerIterator it(L, k); it; ++it)
                if (it.row() != it.col()) it.valueRef() = -1.0;
        Eigen::VectorXd deg = Eigen::VectorXd::Zero(n);
        for (Eigen::Index k = 0; k < L.outerSize(); ++k)
            for (Eigen::SparseMatrix<double>::InnerIterator it(L, k); it; ++it)
                if (it.row() != it.col()) deg(it.row()) += 1.0;
        for (Eigen::Index k = 0; k < L.outerSize(); ++k)
            for (Eigen::SparseMatrix<double>::InnerIterator it(L, k); it; ++it)
                if (it.row() == it.col()) it.valueRef() = deg(it.row());
    }
    L.makeCompressed();
    return L;
}

Result<LaplacianDeformer> LaplacianDeformer::create(const TriMesh& mesh, const std::vector<int>& constrained_vertices,
                                                    const LaplacianOptions& options,
                                                    const std::vector<int>& fixed_vertices) {
    const auto nv = static_cast<int>(mesh.n_vertices());
    if (nv == 0) return make_error(ErrorCode::InvalidInput, "mesh is empty; nothing to deform");
    if (!(options.constraint_weight > 0.0) || !std::isfinite(options.constraint_weight))
        return make_error(ErrorCode::InvalidInput, "constraint_weight must be a positive number");
    if (constrained_vertices.empty() && fixed_vertices.empty())
        return make_error(ErrorCode::InvalidInput, "no constrained or fixed vertex; pick a handle or an anchor");
    std::vector<char> role(static_cast<std::size_t>(nv), 0);  // 1 constrained, 2 fixed
    for (int v : constrained_vertices) {
        if (v < 0 || v >= nv)
            return make_error(ErrorCode::InvalidInput, "constrained vertex " + std::to_string(v) + " is out of range (mesh has " +
                                                           std::to_string(nv) + " vertices)");
        if (role[static_cast<std::size_t>(v)])
            return make_error(ErrorCode::InvalidInput, "constrained vertex " + std::to_string(v) + " is listed twice");
        role[static_cast<std::size_t>(v)] = 1;
    }
    for (int v : fixed_vertices) {
        if (v < 0 || v >= nv)
            return make_error(ErrorCode::InvalidInput, "fixed vertex " + std::to_string(v) + " is out of range (mesh has " +
                                                           std::to_string(nv) + " vertices)");
        if (role[static_cast<std::size_t>(v)] == 1)
            return make_error(ErrorCode::InvalidInput, "vertex " + std::to_string(v) + " is both constrained and fixed");
        if (role[static_cast<std::size_t>(v)] == 2)
            return make_error(ErrorCode::InvalidInput, "fixed vertex " + std::to_string(v) + " is listed twice");
        role[static_cast<std::size_t>(v)] = 2;
    }
    auto L = mesh_laplacian(mesh, options.weights);
    if (!L) return L.error();

    LaplacianDeformer d;
    Impl& im = *d.impl_;
    im.constrained = constrained_vertices;
    im.fixed = fixed_vertices;
    im.L = std::move(*L);
    im.w2 = options.constraint_weight * options.constraint_weight;
    im.rest.resize(nv, 3);
    for (auto v : mesh.vertices()) im.rest.row(v.idx()) = to_eigen(mesh.point(v)).transpose();
    // isolated vertices (no face, hence an empty Laplacian row and column) stay where they are
    std::vector<char> touched(static_cast<std::size_t>(nv), 0);
    for (auto f : mesh.faces())
        for (auto v : mesh.fv_range(f)) touched[static_cast<std::size_t>(v.idx())] = 1;
    im.unknown_of_vertex.assign(static_cast<std::size_t>(nv), -1);
    for (int v = 0; v < nv; ++v) {
        const auto s = static_cast<std::size_t>(v);
        if (role[s] == 2 || (!touched[s] && role[s] != 1)) continue;
        im.unknown_of_vertex[s] = static_cast<int>(im.vertex_of_unknown.size());
        im.vertex_of_unknown.push_back(v);
    }
    for (int v : constrained_vertices) im.unknown_of_constraint.push_back(im.unknown_of_vertex[static_cast<std::size_t>(v)]);
    const auto nu = static_cast<Eigen::Index>(im.vertex_of_unknown.size());
    if (nu == 0) { im.factorizations = 0; return d; }  // everything fixed: solve() returns the rest shape

    // L_u: the columns of L that belong to unknowns (all rows: fixed vertices' rows keep the
    // transition into the anchored region smooth).
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(im.L.nonZeros()));
    for (Eigen::Index k = 0; k < im.L.outerSize(); ++k) {
        const int u = im.unknown_of_vertex[static_cast<std::size_t>(k)];
        if (u < 0) continue;
        for (Eigen::SparseMatrix<double>::InnerIterator it(im.L, k); it; ++it)
            trip.emplace_back(static_cast<int>(it.row()), u, it.value());
    }
    Eigen::SparseMatrix<double> Lu(im.L.rows(), nu);
    Lu.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseMatrix<double> A = (Lu.transpose() * Lu).pruned();
    for (int u : im.unknown_of_constraint) A.coeffRef(u, u) += im.w2;
    A.makeCompressed();
    im.solver.compute(A);
    ++im.factorizations;
    if (im.solver.info() != Eigen::Success)
        return make_error(ErrorCode::SolverFailed,
                          "Laplacian factorisation failed: a part of the mesh has no constrained or fixed vertex");
    return d;
}

Result<Eigen::MatrixX3d> LaplacianDeformer::solve(const Eigen::MatrixX3d& targets) const {
    const Impl& im = *impl_;
    if (targets.rows() != static_cast<Eigen::Index>(im.constrained.size()))
        return make_error(ErrorCode::InvalidInput, "expected " + std::to_string(im.constrained.size()) +
                                                       " constraint positions, got " + std::to_string(targets.rows()));
    if (!targets.allFinite()) return make_error(ErrorCode::InvalidInput, "constraint positions are not finite");
    ++im.solves;
    Eigen::MatrixX3d X = im.rest;
    const auto nu = static_cast<Eigen::Index>(im.vertex_of_unknown.size());
    if (nu == 0) return X;
    // Displacements D from the rest shape: (L_uᵀL_u + w²S) D_u = w² Sᵀ(c - x_rest), because
    // L_u·x_rest,u + L_f·x_rest,f = δ makes the Laplacian term homogeneous in D.
    Eigen::MatrixX3d rhs = Eigen::MatrixX3d::Zero(nu, 3);
    for (std::size_t k = 0; k < im.constrained.size(); ++k)
        rhs.row(im.unknown_of_constraint[k]) +=
            im.w2 * (targets.row(static_cast<Eigen::Index>(k)) - im.rest.row(im.constrained[k]));
    const Eigen::MatrixX3d D = im.solver.solve(rhs);
    if (im.solver.info() != Eigen::Success || !D.allFinite())
        return make_error(ErrorCode::SolverFailed, "Laplacian back-substitution failed");
    for (Eigen::Index u = 0; u < nu; ++u) X.row(im.vertex_of_unknown[static_cast<std::size_t>(u)]) += D.row(u);
    return X;
}

Result<Eigen::MatrixX3d> deform_laplacian(const TriMesh& mesh, const std::vector<int>& constrained_vertices,
                                          const Eigen::MatrixX3d& constraint_positions, const LaplacianOptions& options,
                                          const std::vector<int>& fixed_vertices) {
    auto d = LaplacianDeformer::create(mesh, constrained_vertices, options, fixed_vertices);
    if (!d) return d.error();
    return d->solve(constraint_positions);
}

}  // namespace crownprep::geo
