#pragma once
// KdTree: a static 3-d kd-tree over Eigen points (nanoflann underneath) for nearest-neighbour
// queries in ICP, correspondence search and vertex lookups. Double precision, mm.

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace crownprep::geo {

/// One neighbour found by a query.
struct KdNeighbor {
    std::uint32_t index = 0;     ///< index into the points the tree was built over
    double distance_sq = 0.0;    ///< squared Euclidean distance, mm^2
};

/// Immutable kd-tree over a copy of #P points. Queries are const and thread-safe. Building is
/// O(P log P); a nearest query is O(log P) on average. Ties are broken deterministically (the
/// same tree and query always give the same answer).
class KdTree {
public:
    KdTree();
    /// Builds over `points` (#P, mm; copied). `leaf_size` trades build for query speed.
    explicit KdTree(std::vector<Eigen::Vector3d> points, int leaf_size = 10);
    KdTree(KdTree&&) noexcept;
    KdTree& operator=(KdTree&&) noexcept;
    ~KdTree();

    /// The nearest point to `q`; index 0 and +inf distance for an empty tree.
    KdNeighbor nearest(const Eigen::Vector3d& q) const;
    /// The `k` nearest points, closest first (fewer when the tree holds fewer).
    std::vector<KdNeighbor> k_nearest(const Eigen::Vector3d& q, int k) const;
    /// All points within `radius_mm` of `q`, closest first.
    std::vector<KdNeighbor> within_radius(const Eigen::Vector3d& q, double radius_mm) const;

    std::size_t size() const;
    bool empty() const { return size() == 0; }
    /// The points the tree was built over (empty for a default-constructed tree).
    const std::vector<Eigen::Vector3d>& points() const;

private:
    struct Index;  // owns the points, so that moving a KdTree keeps nanoflann's pointer valid
    std::unique_ptr<Index> index_;
};

}  // namespace crownprep::geo
