#pragma once
// Gingival margin by heuristic (A*-style best-first) search over mesh vertices between user
// picks (paper eq. 1: f(n) = wa·f_dir1 + wb·f_D + wc·f_dir2 + wd·f_C), joined into a closed,
// smoothed, uniformly resampled loop that lies on the surface.

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

class TriangleBvh;

struct MarginOptions {
    // Weights of the evaluation function (each term is per mm of path; see MarginTracer).
    double weight_goal_direction = 0.3;   ///< wa: deviation of a step from the direction to the goal
    double weight_distance = 1.0;         ///< wb: path length (cost so far + straight-line heuristic)
    double weight_continuity = 0.3;       ///< wc: turn between consecutive steps
    double weight_curvature = 4.0;        ///< wd: penalty for leaving concave (k_min < 0) vertices
    /// |k_min| (1/mm) at which the concavity reward saturates; 0 = automatic (the 0.2nd percentile
    /// of k_min over the mesh, i.e. the sharpest creases present).
    double curvature_reference_per_mm = 0.0;
    int curvature_smoothing_iterations = 2;
    /// The search is confined to the capsule of radius max(corridor_min_mm, corridor_factor·|to - from|)
    /// around the straight segment; widened (×4, then unbounded) if no path is found inside it.
    double corridor_min_mm = 1.0;
    double corridor_factor = 0.5;
    double max_pick_distance_mm = 2.0;    ///< picks farther than this from the surface are errors
    /// A pick moves to the most concave vertex within this distance of it (users click *near* the
    /// margin); 0 keeps the nearest vertex.
    double pick_snap_mm = 0.3;
    int smoothing_iterations = 3;         ///< Laplacian rounds on the loop (each re-projected)
    double sample_spacing_mm = 0.15;      ///< spacing of the returned loop
    // propose_margin only:
    /// Candidates lie within this distance of the occlusal axis through the hint (keeps the ring off
    /// the neighbours and the base).
    double proposal_max_radius_mm = 9.0;
    /// Picks taken along the chosen ring and traced with the heuristic search.
    int proposal_picks = 12;
};

/// A closed margin loop on the surface (last point joins the first; not repeated).
struct MarginLine {
    std::vector<Eigen::Vector3d> points;  ///< #P by 3, mm, uniformly spaced, each on the surface
    std::vector<int> pick_points;         ///< per pick, the index of the loop point nearest to it
    double length_mm = 0.0;
};

/// Precomputed margin search on one mesh (adjacency, edge lengths, curvature, normals, BVH).
/// Not thread-safe (queries reuse scratch buffers and a cache of sub-paths): one tracer per thread.
///
/// Step cost from u to v (length ℓ, unit direction d, previous unit direction p, goal direction g):
///   ℓ · (wb + wa·(1 - d·g)/2 + wc·(1 - d·p)/2 + wd·(1 - clamp(-k_min(v)/k_ref, 0, 1)))
/// and the search orders nodes by g(n) + wb·|n - goal| (admissible: every step costs ≥ wb·ℓ).
class MarginTracer {
public:
    /// Errors: InvalidInput (empty mesh, non-finite vertices, bad options).
    [[nodiscard]] static Result<MarginTracer> create(const TriMesh& mesh, const MarginOptions& options = {});

    /// Vertex path (positions, mm) from the vertex nearest `from` to the vertex nearest `to`.
    /// Errors: InvalidInput (a point > max_pick_distance_mm from the surface, the two on different
    /// connected components), NotFound (no path).
    [[nodiscard]] Result<std::vector<Eigen::Vector3d>> path(const Eigen::Vector3d& from, const Eigen::Vector3d& to);

    /// Joins consecutive picks (and the last to the first) with `path`, smooths, re-projects and
    /// resamples the loop. Sub-paths are cached by their end vertices, so after one pick moves only
    /// its two sub-paths are searched again (the drag update).
    /// Errors: InvalidInput (fewer than 3 picks, a pick far from the mesh, picks on different parts,
    /// self-crossing loop), NotFound (a sub-path cannot be found).
    [[nodiscard]] Result<MarginLine> trace_closed(const std::vector<Eigen::Vector3d>& picks);

    /// The vertex nearest a point (index into to_arrays(mesh)), or an error when it is far.
    [[nodiscard]] Result<int> nearest_vertex(const Eigen::Vector3d& p) const;

    const Eigen::VectorXd& k_min() const { return k_min_; }
    double curvature_reference() const { return k_ref_; }
    const MarginOptions& options() const { return options_; }
    const TriangleBvh& bvh() const { return *bvh_; }
    /// Vertices expanded by the last search (for benchmarks and tuning).
    std::size_t last_expanded() const { return last_expanded_; }

    MarginTracer(MarginTracer&&) noexcept;
    MarginTracer& operator=(MarginTracer&&) noexcept;
    ~MarginTracer();

private:
    MarginTracer();
    Result<std::vector<int>> search(int source, int goal);
    int snap_pick(int vertex);
    Result<std::vector<int>> search_in(int source, int goal, double radius);

    MarginOptions options_;
    std::vector<Eigen::Vector3d> positions_;
    std::vector<std::array<std::uint32_t, 3>> triangles_;
    std::vector<int> adj_offset_, adj_;   ///< CSR one-ring
    std::vector<int> component_;
    Eigen::VectorXd k_min_;
    std::vector<double> concavity_cost_;  ///< 1 - clamp(-k_min/k_ref, 0, 1) per vertex
    double k_ref_ = 0.0;
    std::unique_ptr<TriangleBvh> bvh_;
    // Search scratch (stamped so a query does not clear #V arrays).
    std::vector<double> g_;
    std::vector<int> parent_;
    std::vector<std::uint32_t> seen_, closed_, snap_seen_;
    std::uint32_t snap_stamp_ = 0;
    std::uint32_t stamp_ = 0;
    std::size_t last_expanded_ = 0;
    std::map<std::pair<int, int>, std::vector<int>> cache_;
};

/// One-off: trace a closed margin through `picks` on `mesh`. Errors: as MarginTracer.
[[nodiscard]] Result<MarginLine> trace_margin(const TriMesh& mesh, const std::vector<Eigen::Vector3d>& picks,
                                              const MarginOptions& options = {});

}  // namespace crownprep::geo
