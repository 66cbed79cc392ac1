#include "geometry/margin/propose_margin.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "geometry/margin/polyline_on_surface.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

Result<std::vector<Eigen::Vector3d>> propose_margin(const TriMesh& scan,
                                                    const Eigen::Vector3d& hint,
                                                    const MarginOptions& options) {
    auto tracer = MarginTracer::create(scan, options);
    if (!tracer) return tracer.error();
    return propose_margin(*tracer, to_arrays(scan), hint);
}

namespace {

/// The crown's occlusal direction near the hint: the area-weighted mean normal of the faces
/// within `radius` of it (cusps and fossae average out to "up").
Eigen::Vector3d occlusal_direction(const MeshArrays& m, const Eigen::Vector3d& hint,
                                   double radius) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& f : m.triangles) {
        const Eigen::Vector3d& a = m.positions[f[0]];
        if ((a - hint).squaredNorm() > radius * radius) continue;
        sum += (m.positions[f[1]] - a).cross(m.positions[f[2]] - a);
    }
    return sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d::UnitZ();
}

}  // namespace

Result<std::vector<Eigen::Vector3d>> propose_margin(MarginTracer& tracer, const MeshArrays& m,
                                                    const Eigen::Vector3d& hint) {
    // The margin is the concave ring around the crown. In cylindrical coordinates about the
    // occlusal direction through the hint, take the most concave candidates in each angular
    // sector and pick one per sector by dynamic programming over the closed ring: concavity
    // plus the length of the ring, so a crease that runs all the way round wins over a deep
    // groove or a contact with a neighbour that only covers a few sectors.
    const MarginOptions& opt = tracer.options();
    auto seed = tracer.nearest_vertex(hint);
    if (!seed)
        return make_error(seed.error().code, "propose margin: the hint: " + seed.error().message);
    const std::size_t nv = m.num_vertices();
    if (static_cast<std::size_t>(tracer.k_min().size()) != nv)
        return make_error(ErrorCode::InvalidInput,
                          "propose margin: the tracer was built for another mesh");
    const Eigen::Vector3d centre = m.positions[static_cast<std::size_t>(*seed)];
    const Eigen::Vector3d up = occlusal_direction(m, centre, 3.0);
    const Eigen::Vector3d ex = up.unitOrthogonal(), ey = up.cross(ex);
    const double k_ref = std::max(tracer.curvature_reference(), 1e-9);
    constexpr int kSectors = 48, kCandidates = 10;
    constexpr double kMinRadiusMm = 1.5, kMaxDepthMm = 14.0, kCandidateSpacingMm = 0.4;
    const double max_radius = opt.proposal_max_radius_mm;
    struct Candidate {
        int vertex;
        double cost;
    };
    std::vector<std::vector<Candidate>> sectors(kSectors);
    for (std::size_t v = 0; v < nv; ++v) {
        const Eigen::Vector3d d = m.positions[v] - centre;
        const double h = d.dot(up);
        if (h > 0.5 || h < -kMaxDepthMm) continue;  // the margin lies below the occlusal surface
        const double x = d.dot(ex), y = d.dot(ey), r = std::hypot(x, y);
        if (r < kMinRadiusMm || r > max_radius) continue;
        const double cost =
            1.0 - std::clamp(-tracer.k_min()[static_cast<Eigen::Index>(v)] / k_ref, 0.0, 1.0);
        if (cost > 0.9) continue;  // not concave at all
        const int s = std::clamp(
            static_cast<int>((std::atan2(y, x) + M_PI) / (2 * M_PI) * kSectors), 0, kSectors - 1);
        sectors[static_cast<std::size_t>(s)].push_back({static_cast<int>(v), cost});
    }
    int empty = 0;
    for (auto& sec : sectors) {
        std::sort(sec.begin(), sec.end(), [](const Candidate& a, const Candidate& b) {
            return a.cost < b.cost || (a.cost == b.cost && a.vertex < b.vertex);
        });
        std::vector<Candidate> kept;
        for (const auto& c : sec) {
            if (static_cast<int>(kept.size()) == kCandidates) break;
            bool near = false;
            for (const auto& k : kept)
                near = near || (m.positions[static_cast<std::size_t>(k.vertex)] -
                                m.positions[static_cast<std::size_t>(c.vertex)])
                                       .norm() < kCandidateSpacingMm;
            if (!near) kept.push_back(c);
        }
        sec = std::move(kept);
        empty += sec.empty();
    }
    if (empty > kSectors / 4)
        return make_error(ErrorCode::NotFound,
                          "propose margin: no concave crease around the hint in " +
                              std::to_string(empty) + " of " + std::to_string(kSectors) +
                              " directions; place the picks by hand");
    // Closed-ring DP: for each start candidate, the cheapest ring back to it. Empty sectors are
    // skipped (the tracer bridges them).
    std::vector<int> ring;
    for (int s = 0; s < kSectors; ++s)
        if (!sectors[static_cast<std::size_t>(s)].empty()) ring.push_back(s);
    constexpr double kLengthWeight =
        0.35;  // cost per mm of ring, against concavity (0..1 per sector)
    auto pos = [&](const Candidate& c) { return m.positions[static_cast<std::size_t>(c.vertex)]; };
    double best_total = std::numeric_limits<double>::infinity();
    std::vector<int> best_choice;
    const auto& first = sectors[static_cast<std::size_t>(ring[0])];
    for (std::size_t start = 0; start < first.size(); ++start) {
        std::vector<std::vector<double>> cost(ring.size());
        std::vector<std::vector<int>> from(ring.size());
        cost[0].assign(first.size(), std::numeric_limits<double>::infinity());
        cost[0][start] = first[start].cost;
        from[0].assign(first.size(), -1);
        for (std::size_t i = 1; i < ring.size(); ++i) {
            const auto& prev = sectors[static_cast<std::size_t>(ring[i - 1])];
            const auto& cur = sectors[static_cast<std::size_t>(ring[i])];
            cost[i].assign(cur.size(), std::numeric_limits<double>::infinity());
            from[i].assign(cur.size(), -1);
            for (std::size_t b = 0; b < cur.size(); ++b)
                for (std::size_t a = 0; a < prev.size(); ++a) {
                    const double c = cost[i - 1][a] +
                                     kLengthWeight * (pos(prev[a]) - pos(cur[b])).norm() +
                                     cur[b].cost;
                    if (c < cost[i][b]) cost[i][b] = c, from[i][b] = static_cast<int>(a);
                }
        }
        const auto& last = sectors[static_cast<std::size_t>(ring.back())];
        for (std::size_t b = 0; b < last.size(); ++b) {
            const double total =
                cost.back()[b] + kLengthWeight * (pos(last[b]) - pos(first[start])).norm();
            if (total >= best_total) continue;
            best_total = total;
            best_choice.assign(ring.size(), 0);
            int at = static_cast<int>(b);
            for (std::size_t i = ring.size(); i-- > 0;) {
                best_choice[i] = at;
                at = from[i][static_cast<std::size_t>(at)];
            }
        }
    }
    if (best_choice.empty())
        return make_error(ErrorCode::NotFound,
                          "propose margin: no closed ring of concave vertices");
    // Every few sectors becomes a pick; the heuristic search follows the crease in between.
    std::vector<Eigen::Vector3d> picks;
    const std::size_t stride = std::max<std::size_t>(
        1, ring.size() / static_cast<std::size_t>(std::max(3, opt.proposal_picks)));
    for (std::size_t i = 0; i < ring.size(); i += stride)
        picks.push_back(pos(
            sectors[static_cast<std::size_t>(ring[i])][static_cast<std::size_t>(best_choice[i])]));
    auto traced = tracer.trace_closed(picks);
    if (!traced)
        return make_error(traced.error().code, "propose margin: " + traced.error().message);
    return std::move(traced->points);
}

}  // namespace crownprep::geo
