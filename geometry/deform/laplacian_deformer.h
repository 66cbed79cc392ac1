#pragma once
// Laplacian-coordinate surface deformation (stage 6; paper: "transformed from Cartesian to
// Laplacian coordinates ... solving for the least squares system, and based on the invariance of
// the Laplacian coordinates before and after deformation"). Sorkine et al. 2004, "Laplacian
// surface editing"; Lipman et al. 2004. Precompute/solve: factorise once, back-substitute per drag.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

enum class LaplacianWeights {
    Cotangent,  ///< cotangent weights, each cotangent clamped to >= 0 (obtuse angles), uniform on degenerate faces
    Uniform,    ///< graph Laplacian (1 per edge)
};

struct LaplacianOptions {
    LaplacianWeights weights = LaplacianWeights::Cotangent;
    /// w in the least-squares system [L; w·I_c] x = [δ; w·c]: how hard the soft constraints pull
    /// against keeping the Laplacian coordinates (dimensionless; the cotangent Laplacian is
    /// scale-free). The constrained vertices miss their targets by roughly |Lᵀ(Lx - δ)| / w².
    double constraint_weight = 10.0;
};

/// Precomputed Laplacian deformation of one mesh with one set of soft-constrained vertices and an
/// optional set of fixed vertices (hard constraints, kept exactly at their rest positions).
/// Solves for displacements from the rest shape, so a zero displacement of the constraints gives
/// back the rest shape exactly. Vertices that touch no face are kept fixed too.
class LaplacianDeformer {
public:
    /// Builds L (#V by #V), the Laplacian coordinates δ = L·V_rest and the normal equations
    /// (L_uᵀL_u + w²·S_cᵀS_c), and factorises them once (CHOLMOD supernodal Cholesky: the
    /// normal equations have the bi-Laplacian's 2-ring stencil, where supernodes pay off).
    /// \param mesh rest shape, #V vertices, mm (OpenMesh handle indices)
    /// \param constrained_vertices #C distinct vertex indices that solve() moves (soft)
    /// \param fixed_vertices distinct vertex indices that never move (hard); may be empty
    /// \pre every connected component holds a constrained or fixed vertex (else SolverFailed)
    /// Errors: InvalidInput (empty mesh, index out of range, duplicate index, a vertex both
    ///         constrained and fixed, no constraint at all, bad weight), SolverFailed (factorisation).
    [[nodiscard]] static Result<LaplacianDeformer> create(const TriMesh& mesh,
                                                          const std::vector<int>& constrained_vertices,
                                                          const LaplacianOptions& options = {},
                                                          const std::vector<int>& fixed_vertices = {});

    /// New positions of all vertices (#V by 3, mm) for the constrained vertices' targets
    /// (#C by 3, mm, in the order given to create()). Back-substitution only.
    /// Errors: InvalidInput (wrong row count, non-finite), SolverFailed.
    [[nodiscard]] Result<Eigen::MatrixX3d> solve(const Eigen::MatrixX3d& constraint_positions) const;

    const std::vector<int>& constrained_vertices() const;
    const std::vector<int>& fixed_vertices() const;
    /// Rest positions, #V by 3 (mm).
    const Eigen::MatrixX3d& rest_positions() const;
    /// The Laplacian L (#V by #V; rows sum to 0; symmetric, positive semi-definite).
    const Eigen::SparseMatrix<double>& laplacian() const;
    /// How many numeric factorisations this object made (1) and how many solves it ran.
    int factorizations() const;
    int solves() const;

    LaplacianDeformer(LaplacianDeformer&&) noexcept;
    LaplacianDeformer& operator=(LaplacianDeformer&&) noexcept;
    ~LaplacianDeformer();

private:
    LaplacianDeformer();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The Laplacian of `mesh` (#V by #V, L = D - W, rows summing to 0). Cotangent weights are
/// w_ij = ½(max(cot α, 0) + max(cot β, 0)), floored at 1e-6 so that no edge drops out; a
/// degenerate triangle (zero area) contributes ½ per edge (uniform) instead of its cotangents.
/// Errors: InvalidInput (empty mesh, non-finite coordinates).
[[nodiscard]] Result<Eigen::SparseMatrix<double>> mesh_laplacian(const TriMesh& mesh, LaplacianWeights weights);

/// One-off: the deformed positions (#V by 3) of `mesh` with `constrained_vertices` pulled to
/// `constraint_positions` (#C by 3) and `fixed_vertices` kept. Errors: as create() and solve().
[[nodiscard]] Result<Eigen::MatrixX3d> deform_laplacian(const TriMesh& mesh, const std::vector<int>& constrained_vertices,
                                                        const Eigen::MatrixX3d& constraint_positions,
                                                        const LaplacianOptions& options = {},
                                                        const std::vector<int>& fixed_vertices = {});

}  // namespace crownprep::geo
