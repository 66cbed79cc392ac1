#pragma once
// Geodesic distance on a triangle mesh by the heat method: factorise once, two back-substitutions
// per query (Crane, Weischedel, Wardetzky 2013, "Geodesics in heat").

#include <Eigen/Core>
#include <Eigen/SparseCholesky>

#include <array>
#include <memory>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

class TriangleBvh;

enum class HeatBoundary {
    Neumann,   ///< zero normal derivative (the natural condition of the cotan Laplacian); one factorisation
    Averaged,  ///< mean of the Neumann and Dirichlet solutions (Crane et al. §3.2.4: best on open meshes);
               ///< one more factorisation of the heat operator
};

struct HeatOptions {
    /// Time step t = time_factor · h², h = mean edge length (the paper's recommended factor is 1).
    double time_factor = 1.0;
    /// Boundary condition for the heat flow (closed meshes ignore it). Open scans: Averaged.
    HeatBoundary boundary = HeatBoundary::Neumann;
    /// Factorise the two operators on two threads (2 cores is the target machine).
    bool parallel_factorisation = true;
};

/// Precomputed heat-method operators for one mesh. Queries are const and thread-safe.
class HeatGeodesics {
public:
    /// Builds the cotangent Laplacian L (#V by #V, positive semi-definite), the lumped (barycentric)
    /// mass matrix M, and factorises A = M + t·L and L + ε·M with Eigen's SimplicialLDLT (AMD order).
    /// Vertex indices are those of `to_arrays(mesh)` (= TriMesh indices when nothing is deleted).
    /// Errors: InvalidInput (empty mesh, non-finite vertex, all faces degenerate, bad option),
    ///         SolverFailed (factorisation failed).
    [[nodiscard]] static Result<HeatGeodesics> create(const TriMesh& mesh, const HeatOptions& options = {});
    [[nodiscard]] static Result<HeatGeodesics> create(const MeshArrays& mesh, const HeatOptions& options = {});

    /// Approximate geodesic distance (mm) from the source vertex set to every vertex (#V), 0 at the
    /// sources. Vertices on components without a source get +infinity.
    /// Errors: InvalidInput (no source, index out of range), SolverFailed.
    [[nodiscard]] Result<Eigen::VectorXd> distance_from(const std::vector<int>& source_vertices) const;

    /// Distance from a point on (or within 2 mm of) the surface: the heat source is spread over the
    /// corners of the nearest triangle by barycentric weights, and the result is shifted so that the
    /// interpolated distance at the point is 0.
    /// Errors: InvalidInput (point not finite or farther than 2 mm from the surface), SolverFailed.
    [[nodiscard]] Result<Eigen::VectorXd> distance_from_point(const Eigen::Vector3d& surface_point) const;

    int num_vertices() const { return static_cast<int>(positions_.size()); }
    double time_step() const { return t_; }
    double mean_edge_length() const { return h_; }
    /// Lumped vertex areas (mm², #V).
    const Eigen::VectorXd& vertex_areas() const { return mass_; }

    HeatGeodesics(HeatGeodesics&&) noexcept;
    HeatGeodesics& operator=(HeatGeodesics&&) noexcept;
    ~HeatGeodesics();

private:
    HeatGeodesics();
    struct PointSource {
        std::array<int, 3> vertex{};
        std::array<double, 3> weight{};
    };
    Result<Eigen::VectorXd> solve(const Eigen::VectorXd& heat_source, const std::vector<char>& is_source,
                                  const PointSource* point = nullptr) const;

    using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
    std::vector<Eigen::Vector3d> positions_;
    std::vector<std::array<std::uint32_t, 3>> triangles_;
    Eigen::VectorXd mass_;
    std::vector<int> component_;  ///< connected component per vertex
    std::vector<char> boundary_;  ///< vertex on the mesh boundary
    bool has_boundary_ = false;
    double t_ = 0.0, h_ = 0.0;
    HeatOptions options_;
    std::unique_ptr<Solver> heat_;            ///< M + tL (Neumann)
    std::unique_ptr<Solver> heat_dirichlet_;  ///< M + tL with boundary rows/cols replaced (Averaged only)
    std::unique_ptr<Solver> poisson_;         ///< L + εM
    std::unique_ptr<TriangleBvh> bvh_;        ///< for distance_from_point
};

/// One-off: heat-method distance from `source_vertices`. Errors: as HeatGeodesics::create/distance_from.
[[nodiscard]] Result<Eigen::VectorXd> heat_geodesic_distance(const TriMesh& mesh,
                                                             const std::vector<int>& source_vertices,
                                                             const HeatOptions& options = {});

}  // namespace crownprep::geo
