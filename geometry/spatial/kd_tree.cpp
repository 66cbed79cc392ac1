#include "geometry/spatial/kd_tree.h"

#include <nanoflann.hpp>

#include <limits>

namespace crownprep::geo {

namespace {

// nanoflann's dataset adaptor over a vector of Eigen points.
struct PointCloudAdaptor {
    const std::vector<Eigen::Vector3d>* points = nullptr;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
};

using TreeType = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>, PointCloudAdaptor, 3, std::uint32_t>;

}  // namespace

struct KdTree::Index {
    std::vector<Eigen::Vector3d> points;
    PointCloudAdaptor adaptor;
    TreeType tree;
    Index(std::vector<Eigen::Vector3d> pts, int leaf_size)
        : points(std::move(pts)),
          adaptor{&points},
          tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf_size))) {
        tree.buildIndex();
    }
};

KdTree::KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;
KdTree::~KdTree() = default;

KdTree::KdTree(std::vector<Eigen::Vector3d> points, int leaf_size) {
    if (!points.empty()) index_ = std::make_unique<Index>(std::move(points), leaf_size < 1 ? 1 : leaf_size);
}

std::size_t KdTree::size() const { return index_ ? index_->points.size() : 0; }

const std::vector<Eigen::Vector3d>& KdTree::points() const {
    static const std::vector<Eigen::Vector3d> kEmpty;
    return index_ ? index_->points : kEmpty;
}

KdNeighbor KdTree::nearest(const Eigen::Vector3d& q) const {
    KdNeighbor out{0, std::numeric_limits<double>::infinity()};
    if (!index_) return out;
    std::uint32_t idx = 0;
    double d2 = 0.0;
    nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
    rs.init(&idx, &d2);
    index_->tree.findNeighbors(rs, q.data(), nanoflann::SearchParams());
    out.index = idx;
    out.distance_sq = d2;
    return out;
}

std::vector<KdNeighbor> KdTree::k_nearest(const Eigen::Vector3d& q, int k) const {
    std::vector<KdNeighbor> out;
    if (!index_ || k <= 0) return out;
    const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(k), index_->points.size());
    std::vector<std::uint32_t> idx(kk);
    std::vector<double> d2(kk);
    const std::size_t found = index_->tree.knnSearch(q.data(), kk, idx.data(), d2.data());
    out.reserve(found);
    for (std::size_t i = 0; i < found; ++i) out.push_back({idx[i], d2[i]});
    return out;
}

std::vector<KdNeighbor> KdTree::within_radius(const Eigen::Vector3d& q, double radius_mm) const {
    std::vector<KdNeighbor> out;
    if (!index_ || !(radius_mm >= 0.0)) return out;
    std::vector<std::pair<std::uint32_t, double>> matches;
    nanoflann::SearchParams params;
    params.sorted = true;
    index_->tree.radiusSearch(q.data(), radius_mm * radius_mm, matches, params);
    out.reserve(matches.size());
    for (const auto& [i, d2] : matches) out.push_back({i, d2});
    return out;
}

}  // namespace crownprep::geo
