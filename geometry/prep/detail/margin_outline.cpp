#include "geometry/prep/detail/margin_outline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "geometry/cut/cut_along_polyline.h"
#include "geometry/mesh_ops/self_intersections.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo::prep_detail {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxBackStepMm = 0.05;

std::string fmt(double v, const char* f = "%.2f") {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

/// The root part's boundary loop (directed edges whose reverse is absent), in the root's order.
/// Errors: InvalidInput (a non-manifold boundary, none, or more than one loop).
Result<std::vector<std::uint32_t>> root_boundary_loop(const MeshArrays& root) {
    std::unordered_map<std::uint64_t, char> edges;
    edges.reserve(root.triangles.size() * 3);
    auto key = [](std::uint32_t a, std::uint32_t b) {
        return (static_cast<std::uint64_t>(a) << 32) | b;
    };
    for (const auto& t : root.triangles)
        for (int k = 0; k < 3; ++k)
            edges[key(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)])] =
                1;
    std::unordered_map<std::uint32_t, std::uint32_t> next;  // boundary: a -> b
    for (const auto& t : root.triangles)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t[static_cast<std::size_t>(k)],
                                b = t[static_cast<std::size_t>((k + 1) % 3)];
            if (!edges.count(key(b, a))) {
                if (next.count(a))
                    return make_error(
                        ErrorCode::InvalidInput,
                        "preparation: the root part below the margin is not manifold at "
                        "its boundary (the margin touches itself?)");
                next[a] = b;
            }
        }
    if (next.empty())
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the cut left the root without a boundary");
    std::vector<std::uint32_t> loop;
    const std::uint32_t start = next.begin()->first;
    std::uint32_t v = start;
    do {
        loop.push_back(v);
        auto it = next.find(v);
        if (it == next.end() || loop.size() > next.size())
            return make_error(ErrorCode::InvalidInput,
                              "preparation: the root's boundary is not one loop");
        v = it->second;
    } while (v != start);
    if (loop.size() != next.size())
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the root part below the margin has more than one "
                          "boundary loop (is the tooth closed?)");
    return loop;
}

}  // namespace

bool root_folds_at_boundary(const MeshArrays& root, const std::vector<std::uint32_t>& loop) {
    std::vector<char> on(root.positions.size(), 0);
    for (std::uint32_t v : loop) on[v] = 1;
    MeshArrays ring;
    ring.positions = root.positions;
    for (const auto& t : root.triangles)
        if (on[t[0]] || on[t[1]] || on[t[2]]) ring.triangles.push_back(t);
    SelfIntersectionOptions so;
    so.max_pairs = 1;  // the default tolerance (1 nm): the runaway cut's triangles nearly touch
    const auto si = find_self_intersections(ring, so);
    return si && si->intersecting_pairs > 0;
}

std::vector<Eigen::Vector2d> outline_normals(const std::vector<Eigen::Vector2d>& outline,
                                             double half_window_mm) {
    // The normal of the least-squares line through the outline (as a curve: each piece weighted
    // by its length) within ±half_window_mm of arc length: the window slides continuously, so
    // neighbouring normals differ smoothly even where the points wiggle (a cut snapped to mesh
    // vertices), which keeps the ledge's inner edge a near-translate of the margin.
    const std::size_t n = outline.size();
    std::vector<double> cum(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i)
        cum[i + 1] = cum[i] + (outline[(i + 1) % n] - outline[i]).norm();
    const double total = cum.back();
    std::vector<Eigen::Vector2d> normals(n, Eigen::Vector2d::UnitX());
    const double h = std::min(half_window_mm, 0.25 * total);
    for (std::size_t i = 0; i < n; ++i) {
        double W = 0.0;
        Eigen::Vector2d S1 = Eigen::Vector2d::Zero();
        Eigen::Matrix2d S2 = Eigen::Matrix2d::Zero();
        // Walk the segments forward and backward from point i until the window ends; positions
        // are taken relative to point i (better conditioned).
        const Eigen::Vector2d o = outline[i];
        auto add = [&](const Eigen::Vector2d& q0, const Eigen::Vector2d& q1) {
            const double len = (q1 - q0).norm();
            if (!(len > 0)) return;
            const Eigen::Vector2d d = q1 - q0;
            W += len;
            S1 += len * (q0 + 0.5 * d);
            S2 += len * (q0 * q0.transpose() + 0.5 * (q0 * d.transpose() + d * q0.transpose()) +
                         d * d.transpose() / 3.0);
        };
        // The window's two ends (relative to point i): their chord orients the line.
        Eigen::Vector2d ends[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
        for (int dir : {+1, -1}) {
            double left = h;
            std::size_t k = i;
            Eigen::Vector2d& end = ends[dir > 0 ? 0 : 1];
            for (std::size_t steps = 0; steps < n && left > 0; ++steps) {
                const std::size_t j = dir > 0 ? (k + 1) % n : (k + n - 1) % n;
                const Eigen::Vector2d a = outline[k] - o, b = outline[j] - o;
                const double len = (b - a).norm();
                if (len >= left) {
                    end = a + (left / len) * (b - a);
                    add(a, end);
                    left = 0;
                } else {
                    add(a, b);
                    end = b;
                    left -= len;
                }
                k = j;
            }
        }
        if (!(W > 0)) continue;
        const Eigen::Vector2d mean = S1 / W;
        const Eigen::Matrix2d C = S2 / W - mean * mean.transpose();
        // Principal direction of the symmetric 2x2 covariance.
        const double a = C(0, 0), b = C(0, 1), c = C(1, 1);
        const double theta = 0.5 * std::atan2(2.0 * b, a - c);
        Eigen::Vector2d t(std::cos(theta), std::sin(theta));
        // Which way the line runs: along the window's chord (about 2·half_window long), not the
        // step between the immediate neighbours: where the cut leaves a cluster of points within
        // a µm of each other (slivers of a coarse mesh), or where the margin runs along the
        // axis, the neighbours' step is noise and can point backwards, which would turn the
        // normal inward. On a degenerate window (no chord), counter-clockwise about the origin.
        Eigen::Vector2d fwd = ends[0] - ends[1];
        if (!(fwd.squaredNorm() > 1e-12)) fwd = Eigen::Vector2d(-o.y(), o.x());
        if (t.dot(fwd) < 0) t = -t;
        normals[i] = Eigen::Vector2d(t.y(), -t.x());
    }
    return normals;
}

std::size_t remove_swallowtails(std::vector<Eigen::Vector3d>& row, std::size_t max_span,
                                double max_angle_rad) {
    const std::size_t n = row.size();
    if (n < 4) return 0;
    auto xy = [&](std::size_t i) { return Eigen::Vector2d(row[i % n].head<2>()); };
    auto step = [&](std::size_t i) {  // polar angle from point i to i+1
        const Eigen::Vector2d a = xy(i), b = xy(i + 1);
        return std::atan2(cross2(a, b), a.dot(b));
    };
    // Proper crossing of segments (p, q) and (r, t): parameters along both.
    auto cross_at = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r,
                       const Eigen::Vector2d& t, double& u, double& v) {
        const Eigen::Vector2d d1 = q - p, d2 = t - r;
        const double den = cross2(d1, d2);
        if (!(std::abs(den) > 0.0)) return false;
        u = cross2(r - p, d2) / den;
        v = cross2(r - p, d1) / den;
        return u > 0.0 && u < 1.0 && v > 0.0 && v < 1.0;
    };
    // A polar angle difference (wrapped) between points a and b.
    auto apart = [&](std::size_t a, std::size_t b) {
        const Eigen::Vector2d p = xy(a), q = xy(b);
        return std::abs(std::atan2(cross2(p, q), p.dot(q)));
    };
    std::size_t removed = 0;
    for (std::size_t k = 0; k < n; ++k) {
        if (step(k) >= 0.0) continue;
        // A backward step: look for the loop around it, segment i before and j after crossing,
        // both within max_angle of it (a swallowtail is local; far segments never belong to it).
        bool found = false;
        for (std::size_t span = 2; span <= max_span && span < n - 1 && !found; ++span)
            for (std::size_t back = 0; back <= span && !found; ++back) {
                const std::size_t i = (k + n - back) % n, j = (k + span - back) % n;
                if (back > n / 2 || span - back > n / 2) continue;
                if (apart(i, k) > max_angle_rad || apart(j, k) > max_angle_rad) continue;
                double u = 0, v = 0;
                if (!cross_at(xy(i), xy(i + 1), xy(j), xy(j + 1), u, v)) continue;
                // Collapse the points strictly inside the loop (i+1 .. j) onto the crossing.
                const Eigen::Vector3d A = row[i] + u * (row[(i + 1) % n] - row[i]);
                const Eigen::Vector3d B = row[j] + v * (row[(j + 1) % n] - row[j]);
                const Eigen::Vector3d X(A.x(), A.y(), 0.5 * (A.z() + B.z()));
                for (std::size_t m = (i + 1) % n; m != (j + 1) % n; m = (m + 1) % n) row[m] = X;
                ++removed;
                found = true;
            }
    }
    return removed;
}

int outline_winding(const std::vector<Eigen::Vector2d>& outline, int& bad_index,
                    double allow_back_mm) {
    bad_index = -1;
    const std::size_t n = outline.size();
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d& a = outline[i];
        const Eigen::Vector2d& b = outline[(i + 1) % n];
        const double d = std::atan2(cross2(a, b), a.dot(b));
        total += d;
        const bool back = a == b                ? false  // a shared (collapsed) point
                          : allow_back_mm > 0.0 ? -d * std::min(a.norm(), b.norm()) > allow_back_mm
                                                : !(d > 0.0);
        if (back && bad_index < 0) bad_index = static_cast<int>(i);
    }
    const int turns = static_cast<int>(std::lround(total / (2 * kPi)));
    return turns;
}

double make_star_shaped(std::vector<Eigen::Vector2d>& xy,
                        const std::vector<Eigen::Vector2d>& tangents, double min_step_rad,
                        std::size_t* worst_index) {
    const std::size_t n = xy.size();
    double max_shift = 0.0;
    std::size_t worst = 0;
    auto step = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return std::atan2(cross2(a, b), a.dot(b));
    };
    auto fail = [&](std::size_t k) {
        if (worst_index) *worst_index = k;
        return 1e300;
    };
    if (n < 2) return 0.0;
    // The sweep pushes points forward only, so where it starts matters: a start inside a
    // cluster of back-stepping points (the loop's first point is wherever the cut's boundary
    // walk began) would leave the cluster's last points ahead of the first, which never moves.
    // Start after the largest forward step instead: its predecessor lies far behind, the closing
    // step stays forward, and the result does not depend on the loop's first index.
    std::size_t start = 0;
    double largest = -1e300;
    for (std::size_t k = 0; k < n; ++k) {
        const double d = step(xy[(k + n - 1) % n], xy[k]);
        if (d > largest) {
            largest = d;
            start = k;
        }
    }
    for (std::size_t m = 1; m < n; ++m) {
        const std::size_t k = (start + m) % n;
        const Eigen::Vector2d& prev = xy[(k + n - 1) % n];
        if (xy[k] == prev) continue;  // a collapsed swallowtail: one point shared on purpose
        if (step(prev, xy[k]) >= min_step_rad) continue;
        // Newton on s: step(prev, p + s·t) = min_step (the angle grows ~ t·e_θ / ρ per mm).
        const Eigen::Vector2d p0 = xy[k];
        double s = 0.0;
        for (int it = 0; it < 8; ++it) {
            const Eigen::Vector2d p = p0 + s * tangents[k];
            const double f = step(prev, p) - min_step_rad;
            const double rho2 = std::max(p.squaredNorm(), 1e-18);
            const double df = cross2(p, tangents[k]) / rho2;
            if (!(df > 1e-12)) return fail(k);  // the tangent does not advance the angle
            s -= f / df;
            if (std::abs(f) < 1e-14) break;
        }
        xy[k] = p0 + s * tangents[k];
        if (std::abs(s) > max_shift) {
            max_shift = std::abs(s);
            worst = k;
        }
    }
    const std::size_t last = (start + n - 1) % n;
    if (xy[last] != xy[start] && step(xy[last], xy[start]) < min_step_rad) return fail(last);
    if (worst_index) *worst_index = worst;
    return max_shift;
}

std::string describe_azimuth(const Eigen::Vector2d& direction, const Eigen::Vector2d* mesial,
                             const Eigen::Vector2d* lingual) {
    if (mesial && lingual) {
        const double a = direction.dot(*mesial), b = direction.dot(*lingual);
        double phi = std::atan2(b, a) * 180.0 / kPi;  // 0 mesial, 90 lingual
        if (phi < 0) phi += 360.0;
        static const char* names[8] = {"mesial", "mesio-lingual", "lingual", "disto-lingual",
                                       "distal", "disto-buccal",  "buccal",  "mesio-buccal"};
        return names[static_cast<int>(std::floor((phi + 22.5) / 45.0)) % 8];
    }
    double phi = std::atan2(direction.y(), direction.x()) * 180.0 / kPi;
    if (phi < 0) phi += 360.0;
    return "at azimuth " + fmt(phi, "%.0f") + "°";
}

Result<MarginOutline> make_margin_outline(const TriMesh& tooth,
                                          const std::vector<Eigen::Vector3d>& margin,
                                          const AxisFrame& frame, double top_z,
                                          double normal_half_window_mm) {
    CutOptions co;
    co.crown_point = frame.to_world(Eigen::Vector3d(0, 0, top_z + 10.0));
    // Finer snapping than the cut's default (0.2 of an edge): the ledge is built from the cut
    // loop, and a loop that wiggles about the margin makes the width depend on the exact section
    // direction by a few µm. At most 0.005 mm (0.05 of a 0.1 mm edge; less on coarse meshes).
    double edge_sum = 0.0;
    std::size_t edge_n = 0;
    for (auto e : tooth.edges()) {
        edge_sum += tooth.calc_edge_length(e);
        ++edge_n;
    }
    const double mean_edge = edge_n ? edge_sum / static_cast<double>(edge_n) : 0.1;
    const double fine = std::clamp(0.005 / std::max(mean_edge, 1e-6), 0.005, 0.05);
    // On a coarse mesh with slivers at the margin (a fused tooth), such fine snapping can make the
    // cut run away: on sample seed 2's fused tooth it left ~100 boundary vertices within 0.1 µm
    // and a root whose triangles there cross each other. The root is the design's own surface,
    // so a cut that folds it is redone with coarser snapping (the cut's own choices: 0.05, 0.2);
    // if every cut folds there (the tooth itself crosses itself at the margin), the fine one stays.
    std::vector<double> fractions{fine};
    for (double f : {0.05, 0.2})
        if (f > fractions.back()) fractions.push_back(f);
    MarginOutline out;
    std::vector<std::uint32_t> loop;
    bool have = false;
    for (std::size_t attempt = 0; attempt < fractions.size(); ++attempt) {
        co.snap_fraction = fractions[attempt];
        auto cut = cut_along_polyline(tooth, margin, co);
        if (!cut) {
            if (have) break;  // keep the finer cut that worked
            return make_error(
                cut.error().code,
                "preparation: cutting the tooth along the margin failed: " + cut.error().message);
        }
        MeshArrays root = to_arrays(cut->rest);
        auto walked = root_boundary_loop(root);
        if (!walked) {
            if (have) break;
            return walked.error();
        }
        const bool folded = root_folds_at_boundary(root, *walked);
        if (!have || !folded) {
            out.root = std::move(root);
            loop = std::move(*walked);
            have = true;
        }
        if (!folded) break;
    }
    // The root runs its boundary clockwise seen from occlusal; the crown side counter-clockwise.
    std::reverse(loop.begin(), loop.end());
    std::vector<Eigen::Vector2d> xy(loop.size());
    out.local.resize(loop.size());
    out.min_z = 1e300;
    out.max_z = -1e300;
    for (std::size_t i = 0; i < loop.size(); ++i) {
        out.local[i] = frame.to_local(out.root.positions[loop[i]]);
        xy[i] = out.local[i].head<2>();
        out.min_z = std::min(out.min_z, out.local[i].z());
        out.max_z = std::max(out.max_z, out.local[i].z());
    }
    int bad = -1;
    // The cut snaps to mesh vertices, so where the margin runs steeply along the axis its
    // projection may step back by a few µm; the design smooths that out (make_star_shaped).
    const int turns = outline_winding(xy, bad, kMaxBackStepMm);
    if (turns == 0)
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the axis does not pass through the margin loop (the margin "
                          "projected on the plane perpendicular to the axis does not surround it); "
                          "check the axis origin");
    if (turns < 0)
        return make_error(
            ErrorCode::InvalidInput,
            "preparation: the margin runs the wrong way round the axis: the tooth mesh "
            "is inside out or the axis points apically (it must point occlusally)");
    if (turns != 1 || bad >= 0)
        return make_error(
            ErrorCode::InvalidInput,
            "preparation: the margin outline is not star-shaped about the axis (it "
            "turns back near margin point " +
                std::to_string(std::max(bad, 0)) + ", " +
                describe_azimuth(xy[static_cast<std::size_t>(std::max(bad, 0))].normalized(),
                                 nullptr, nullptr) +
                "); check the axis and the margin");
    out.loop = std::move(loop);
    out.normal = outline_normals(xy, normal_half_window_mm);
    return out;
}

std::vector<Eigen::Vector3d> thin_loop(const std::vector<Eigen::Vector3d>& loop,
                                       double min_spacing_mm) {
    std::vector<Eigen::Vector3d> out;
    out.reserve(loop.size());
    for (const auto& p : loop)
        if (out.empty() || (p - out.back()).norm() >= min_spacing_mm) out.push_back(p);
    while (out.size() > 3 && (out.back() - out.front()).norm() < min_spacing_mm) out.pop_back();
    return out;
}

Result<std::vector<Eigen::Vector3d>> shift_margin(const TriangleBvh& bvh, const AxisFrame& frame,
                                                  const std::vector<Eigen::Vector3d>& margin,
                                                  double dh_mm) {
    std::vector<Eigen::Vector2d> xy(margin.size());
    for (std::size_t i = 0; i < margin.size(); ++i) xy[i] = frame.to_local(margin[i]).head<2>();
    // outline_normals wants counter-clockwise order; map back when the input runs clockwise.
    int bad = -1;
    const bool reversed = outline_winding(xy, bad) < 0;
    if (reversed) std::reverse(xy.begin(), xy.end());
    std::vector<Eigen::Vector2d> normals = outline_normals(xy, 0.5);
    if (reversed) std::reverse(normals.begin(), normals.end());
    std::vector<Eigen::Vector3d> out(margin.size());
    for (std::size_t i = 0; i < margin.size(); ++i) {
        const Eigen::Vector3d q = margin[i] + dh_mm * frame.ez();
        const Eigen::Vector3d n =
            frame.dir_to_world(Eigen::Vector3d(normals[i].x(), normals[i].y(), 0.0));
        double best = 1e300;
        for (double sgn : {1.0, -1.0}) {
            const auto hit = bvh.intersect(q, sgn * n, 3.0);
            if (hit && hit->t < best) {
                best = hit->t;
                out[i] = hit->point;
            }
        }
        // Exactly on the surface already (a zero shift, or a ray starting on a face).
        if (best > 1e299) {
            const auto cp = bvh.closest_point(q);
            if (cp && cp->distance < 1e-9) {
                out[i] = cp->point;
                best = 0;
            }
        }
        if (best > 1e299)
            return make_error(
                ErrorCode::InvalidInput,
                "preparation: the margin cannot move " + fmt(dh_mm) +
                    " mm along the axis at margin point " + std::to_string(i) +
                    ": no tooth surface within 3 mm of there; use a smaller margin height");
    }
    return out;
}

}  // namespace crownprep::geo::prep_detail
