#include "geometry/evaluate/preparation_evaluator.h"

// [SECTION] input checks and small helpers
// [SECTION] one cross-section: slice, orient the profile, measure
// [SECTION] statistics of the parameters
// [SECTION] occlusal samples
// [SECTION] maps, pulp, continuity
// [SECTION] PreparationEvaluator

#include <Eigen/Geometry>

#include <array>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <thread>

#include "geometry/evaluate/margin_outline.h"
#include "geometry/evaluate/mesh_slicer.h"
#include "geometry/evaluate/prepared_region.h"
#include "geometry/evaluate/surface_distance.h"
#include "geometry/registration/vertex_normals.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

const char* to_string(AxisSource s) {
    switch (s) {
        case AxisSource::Given:
            return "given";
        case AxisSource::ManualMargin:
            return "manual_inner_margin";
        case AxisSource::InnerMargin:
            return "inner_margin";
    }
    return "unknown";
}

double signed_volume(const MeshArrays& m) {
    double v = 0.0;
    for (const auto& t : m.triangles)
        v += m.positions[t[0]].dot(m.positions[t[1]].cross(m.positions[t[2]]));
    return v / 6.0;
}

namespace {

// ---------------------------------------------------------------------------------------------
// [SECTION] input checks and small helpers
// ---------------------------------------------------------------------------------------------

Result<void> check_closed_mesh(const TriMesh& m, const char* which) {
    if (m.n_faces() == 0)
        return make_error(ErrorCode::InvalidInput,
                          std::string("evaluate: the ") + which + " mesh has no faces");
    for (auto v : m.vertices())
        if (!to_eigen(m.point(v)).allFinite())
            return make_error(ErrorCode::InvalidInput, std::string("evaluate: the ") + which +
                                                           " mesh has a non-finite vertex (" +
                                                           std::to_string(v.idx()) + ")");
    std::size_t boundary = 0;
    for (auto e : m.edges())
        if (m.is_boundary(e)) ++boundary;
    if (boundary > 0)
        return make_error(
            ErrorCode::InvalidInput,
            std::string("evaluate: the ") + which + " mesh is open (" + std::to_string(boundary) +
                " boundary edges); the evaluation needs closed surfaces (fill the holes first)");
    return {};
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
}

int wrap(int i, int n) {
    return ((i % n) + n) % n;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] one cross-section: slice, orient the profile, measure
// ---------------------------------------------------------------------------------------------

class AngularFaceIndex;

struct SectionContext {
    const MeshSlicer& after;
    const MeshSlicer& original;
    const std::vector<double>& distance;
    double tolerance = 0.01;
    double noise_sigma = 0.0;
    const Axis& axis;
    const MarginOutline& outline;
    const EvaluateOptions& options;
    const AngularFaceIndex* after_faces = nullptr;  ///< the crown band (see crown_band)
    const AngularFaceIndex* original_faces = nullptr;
};

// The faces of the crown band sorted into 1° sectors about the axis, so that a section only
// tests the faces in the few sectors its half-plane crosses (plus those near the axis, which
// every section may cross): a section then costs a fraction of a pass over the mesh.
class AngularFaceIndex {
  public:
    static constexpr int kSectors = 360;
    static constexpr double kCentralMm =
        2.0;  ///< faces nearer the axis are in every section's list

    AngularFaceIndex(const MeshArrays& m, const std::vector<std::uint32_t>& faces, const Axis& axis,
                     const Eigen::Vector3d& e1, const Eigen::Vector3d& e2)
        : axis_(axis), e1_(e1), e2_(e2), faces_(m.triangles.size()), sectors_(kSectors) {
        for (std::uint32_t f : faces) {
            const auto& t = m.triangles[f];
            const Eigen::Vector3d c =
                (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
            double b = 0.0;
            for (auto v : t) b = std::max(b, (m.positions[v] - c).norm());
            const Eigen::Vector2d xy = project(c);
            const double r = xy.norm();
            if (r - b < kCentralMm) {
                central_.push_back(f);
                continue;
            }
            const double phi = std::atan2(xy.y(), xy.x()), half = std::asin(std::min(1.0, b / r));
            const int s0 = sector(phi - half), n = sector_span(2.0 * half);
            for (int k = 0; k <= n; ++k) sectors_[(s0 + k) % kSectors].push_back(f);
        }
    }

    /// Candidate faces for the section line from `from` along `inward` (axis-plane directions,
    /// world) up to `length` mm: the central faces and those of the sectors the line crosses
    /// outside the central disc, each once.
    std::vector<std::uint32_t> candidates(const Eigen::Vector3d& from,
                                          const Eigen::Vector3d& inward, double length) const {
        const Eigen::Vector2d p = project(from), d(inward.dot(e1_), inward.dot(e2_));
        std::vector<char> hit(kSectors, 0);
        constexpr int kSamples = 64;
        for (int i = 0; i <= kSamples; ++i) {
            const Eigen::Vector2d q = p + (-2.5 + (length + 2.5) * i / kSamples) * d;
            if (q.norm() < kCentralMm) continue;
            const int s = sector(std::atan2(q.y(), q.x()));
            for (int k = -2; k <= 2; ++k) hit[((s + k) % kSectors + kSectors) % kSectors] = 1;
        }
        // A face spanning several crossed sectors is listed once (a repeated face would cut twice).
        std::vector<std::uint32_t> out = central_;
        std::vector<char> seen(faces_, 0);
        for (int s = 0; s < kSectors; ++s)
            if (hit[s])
                for (std::uint32_t f : sectors_[s])
                    if (!seen[f]) {
                        seen[f] = 1;
                        out.push_back(f);
                    }
        return out;
    }

  private:
    Eigen::Vector2d project(const Eigen::Vector3d& x) const {
        const Eigen::Vector3d d = x - axis_.origin;
        return {d.dot(e1_), d.dot(e2_)};
    }
    static int sector(double phi) {
        const double a = std::fmod(phi + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
        return std::min(kSectors - 1, static_cast<int>(a / (2.0 * std::numbers::pi) * kSectors));
    }
    static int sector_span(double angle) {
        return std::min(
            kSectors - 1,
            static_cast<int>(std::ceil(angle / (2.0 * std::numbers::pi) * kSectors)) + 1);
    }

    Axis axis_;
    Eigen::Vector3d e1_, e2_;
    std::size_t faces_ = 0;
    std::vector<std::uint32_t> central_;
    std::vector<std::vector<std::uint32_t>> sectors_;
};

// Faces reaching above `min_height` along the axis (centroid height + bounding radius).
std::vector<std::uint32_t> crown_band(const MeshArrays& m, const Axis& axis, double min_height) {
    std::vector<std::uint32_t> out;
    for (std::uint32_t f = 0; f < m.triangles.size(); ++f) {
        double top = -std::numeric_limits<double>::infinity();
        for (auto v : m.triangles[f])
            top = std::max(top, (m.positions[v] - axis.origin).dot(axis.direction));
        if (top >= min_height) out.push_back(f);
    }
    return out;
}

// Index of the polyline point nearest to p (over all polylines), by segment distance.
bool nearest_on(const std::vector<SlicePolyline>& polys, const Eigen::Vector3d& p,
                std::size_t& which, int& index) {
    double best = std::numeric_limits<double>::infinity();
    bool found = false;
    for (std::size_t k = 0; k < polys.size(); ++k) {
        const auto& pts = polys[k].points;
        const int n = static_cast<int>(pts.size());
        for (int i = 0; i < n; ++i) {
            const int j = i + 1 < n ? i + 1 : (polys[k].closed ? 0 : i);
            const Eigen::Vector3d a = pts[i].position, b = pts[j].position;
            const Eigen::Vector3d ab = b - a;
            const double t = ab.squaredNorm() > 0.0
                                 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0)
                                 : 0.0;
            const double d = (a + t * ab - p).squaredNorm();
            if (d < best) {
                best = d;
                which = k;
                index = t < 0.5 ? i : j;
                found = true;
            }
        }
    }
    return found;
}

// Walks a polyline from `start` in direction `dir` (±1), calling visit(index) for every point after
// `start` until it returns false, the walk wraps around, or an open end is reached.
template <class F>
void walk(const SlicePolyline& pl, int start, int dir, F&& visit) {
    const int n = static_cast<int>(pl.points.size());
    int i = start;
    for (int steps = 1; steps < n; ++steps) {
        const int j = i + dir;
        if (!pl.closed && (j < 0 || j >= n)) return;
        i = wrap(j, n);
        if (!visit(i)) return;
    }
}

// The prepared profile: from 1.5 mm of root below the margin crossing nearest to the outline
// point, inward over the shoulder and up the wall onto the occlusal surface, up to the axis.
bool extract_profile(const SectionContext& cx, const SlicePolyline& pl, int near,
                     ShoulderSection& sec, std::vector<double>& dist) {
    const int n = static_cast<int>(pl.points.size());
    if (n < 3) return false;
    std::vector<double> d(n);
    for (int i = 0; i < n; ++i) d[i] = MeshSlicer::interpolate(cx.distance, pl.points[i]);
    auto unchanged = [&](int i) { return d[i] <= cx.tolerance; };

    // The margin crossing nearest (by arc length) to the outline point.
    double best_arc = std::numeric_limits<double>::infinity();
    int last_root = -1, forward = 1;
    for (int dir : {1, -1}) {
        double arc = 0.0;
        int prev = near;
        walk(pl, near, dir, [&](int i) {
            arc += (pl.points[i].position - pl.points[prev].position).norm();
            if (arc > 3.0 || arc >= best_arc) return false;
            if (unchanged(prev) != unchanged(i)) {
                best_arc = arc;
                last_root = unchanged(prev) ? prev : i;
                forward = unchanged(prev) ? dir : -dir;
                return false;
            }
            prev = i;
            return true;
        });
    }
    if (last_root < 0) {
        sec.note = "no margin crossing within 3 mm of the outline point";
        return false;
    }
    const Eigen::Vector3d& P = sec.origin;
    auto uv = [&](const Eigen::Vector3d& x) {
        return Eigen::Vector2d((x - P).dot(sec.u_axis), (x - P).dot(sec.v_axis));
    };
    const double u_stop = (cx.axis.origin - P).dot(sec.u_axis);

    std::vector<int> root{last_root};
    double arc = 0.0;
    walk(pl, last_root, -forward, [&](int i) {
        arc += (pl.points[i].position - pl.points[root.back()].position).norm();
        root.push_back(i);
        return arc < 1.5;
    });
    std::reverse(root.begin(), root.end());
    std::vector<int> order = root;
    arc = 0.0;
    double changed_arc = 0.0, unchanged_run = 0.0;
    const std::size_t limit = static_cast<std::size_t>(n);
    walk(pl, last_root, forward, [&](int i) {
        if (order.size() >= limit) return false;
        const double step = (pl.points[i].position - pl.points[order.back()].position).norm();
        arc += step;
        if (unchanged(i)) {
            unchanged_run += step;
        } else {
            changed_arc += step;
            unchanged_run = 0.0;
        }
        // Back on untouched surface for a while after the preparation: the far side; stop.
        if (changed_arc > 1.0 && unchanged_run > 0.5) return false;
        if (uv(pl.points[i].position).x() > u_stop) return false;
        order.push_back(i);
        return arc < 40.0;
    });
    sec.profile.clear();
    dist.clear();
    for (int i : order) {
        sec.profile.push_back(uv(pl.points[i].position));
        dist.push_back(d[i]);
    }
    return sec.profile.size() >= 3;
}

// The original surface in the same plane, for display: from below the margin up to the axis.
void extract_original(const SectionContext& cx, const std::vector<SlicePolyline>& polys,
                      ShoulderSection& sec) {
    std::size_t which = 0;
    int near = 0;
    if (!nearest_on(polys, sec.origin, which, near)) return;
    const auto& pl = polys[which];
    const Eigen::Vector3d& P = sec.origin;
    auto uv = [&](int i) {
        const Eigen::Vector3d x = pl.points[i].position - P;
        return Eigen::Vector2d(x.dot(sec.u_axis), x.dot(sec.v_axis));
    };
    // "Up" is the direction in which the surface rises over its first 0.5 mm.
    int up = 1;
    {
        double rise[2] = {0.0, 0.0};
        for (int k = 0; k < 2; ++k) {
            const int dir = k == 0 ? 1 : -1;
            double arc = 0.0;
            int prev = near;
            walk(pl, near, dir, [&](int i) {
                arc += (pl.points[i].position - pl.points[prev].position).norm();
                prev = i;
                rise[k] = uv(i).y();
                return arc < 0.5;
            });
        }
        up = rise[0] >= rise[1] ? 1 : -1;
    }
    const double u_stop = (cx.axis.origin - P).dot(sec.u_axis);
    std::vector<int> down{near};
    double arc = 0.0;
    walk(pl, near, -up, [&](int i) {
        arc += (pl.points[i].position - pl.points[down.back()].position).norm();
        down.push_back(i);
        return arc < 1.5;
    });
    std::reverse(down.begin(), down.end());
    arc = 0.0;
    walk(pl, near, up, [&](int i) {
        if (uv(i).x() > u_stop || down.size() >= pl.points.size()) return false;
        arc += (pl.points[i].position - pl.points[down.back()].position).norm();
        down.push_back(i);
        return arc < 40.0;
    });
    sec.original_profile.clear();
    for (int i : down) sec.original_profile.push_back(uv(i));
}

// A sharp corner of the outline: concave by more than 20° within ±1 mm (the inner outline has a
// corner there), or convex by more than 70° (a radius under ~1.6 mm, near a 1 mm shoulder's).
constexpr double kCornerWindowMm = 1.0;
bool sharp_corner(double turn_rad) {
    return turn_rad < -20.0 * std::numbers::pi / 180.0 ||
           turn_rad > 70.0 * std::numbers::pi / 180.0;
}

ShoulderSection compute_section(const SectionContext& cx, double angle) {
    ShoulderSection sec;
    sec.angle_rad = angle;
    sec.v_axis = cx.axis.direction;
    const auto hit = cx.outline.at_angle(angle, cx.options.outline_chord_mm);
    if (!hit) {
        sec.note = "the direction misses the margin outline";
        return sec;
    }
    sec.origin = hit->point;
    sec.u_axis = -hit->outward;
    const Eigen::Vector3d normal = cx.axis.direction.cross(hit->outward).normalized();
    const double offset = normal.dot(hit->point);
    // Only the faces near the crown (above the margin's lowest point less the root window) and
    // not beyond the axis matter: the profile runs from below the margin to the axis.
    const double u_limit =
        sec.u_axis.dot(sec.origin) + (cx.axis.origin - sec.origin).dot(sec.u_axis) + 0.5;
    const double length = (cx.axis.origin - sec.origin).dot(sec.u_axis) + 0.5;
    const auto after_faces = cx.after_faces->candidates(sec.origin, sec.u_axis, length);
    const auto polys = cx.after.slice(normal, offset, &after_faces, sec.u_axis, u_limit);
    std::size_t which = 0;
    int near = 0;
    if (!nearest_on(polys, sec.origin, which, near)) {
        sec.note = "the section plane misses the prepared mesh";
        return sec;
    }
    std::vector<double> dist;
    if (!extract_profile(cx, polys[which], near, sec, dist)) {
        if (sec.note.empty()) sec.note = "no profile through the margin";
        return sec;
    }
    const auto original_faces = cx.original_faces->candidates(sec.origin, sec.u_axis, length);
    extract_original(cx, cx.original.slice(normal, offset, &original_faces, sec.u_axis, u_limit),
                     sec);
    ProfileOptions po = cx.options.profile;
    po.noise_sigma_mm = std::max(po.noise_sigma_mm, cx.noise_sigma);
    measure_shoulder_profile(sec, dist, cx.tolerance, po);
    sec.outline_turn_rad = cx.outline.turn_rad(hit->arc_mm, kCornerWindowMm);
    if (sharp_corner(sec.outline_turn_rad)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%ssharp %s outline corner (%.0f° turn within ±%.0f mm)",
                      sec.note.empty() ? "" : "; ",
                      sec.outline_turn_rad < 0.0 ? "concave" : "convex",
                      std::abs(sec.outline_turn_rad) * 180.0 / std::numbers::pi, kCornerWindowMm);
        sec.note += buf;
    }
    return sec;
}

std::vector<ShoulderSection> compute_sections(const SectionContext& cx, int count, double step,
                                              const Progress& progress,
                                              std::atomic<bool>& cancelled) {
    std::vector<ShoulderSection> out(count);
    std::atomic<int> next{0};
    auto work = [&]() {
        for (int k = next++; k < count; k = next++) {
            if (progress.cancelled()) {
                cancelled = true;
                return;
            }
            out[k] = compute_section(cx, k * step);
        }
    };
    const int threads = std::clamp(cx.options.threads, 1, count);
    if (threads == 1) {
        work();
    } else {
        std::vector<std::thread> pool;
        for (int t = 0; t < threads; ++t) pool.emplace_back(work);
        for (auto& th : pool) th.join();
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] statistics of the parameters
// ---------------------------------------------------------------------------------------------

ParameterStats make_stats(std::vector<double> values, const std::optional<double>& design) {
    ParameterStats p;
    p.values = std::move(values);
    p.summary = summarize(p.values);
    p.design = design;
    if (design) p.error = summarize(absolute_errors(p.values, *design));
    return p;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] occlusal samples
// ---------------------------------------------------------------------------------------------

bool inside_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p,
                    double inset) {
    bool inside = false;
    double min_d2 = std::numeric_limits<double>::infinity();
    const std::size_t n = poly.size();
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
        const Eigen::Vector2d& a = poly[i];
        const Eigen::Vector2d& b = poly[j];
        if ((a.y() > p.y()) != (b.y() > p.y()) &&
            p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
            inside = !inside;
        const Eigen::Vector2d ab = b - a;
        const double t =
            ab.squaredNorm() > 0.0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
        min_d2 = std::min(min_d2, (a + t * ab - p).squaredNorm());
    }
    return inside && min_d2 >= inset * inset;
}

// The first front-facing hit of a ray from outside a closed mesh. A ray through a shared vertex
// or along an edge can slip between the triangles and report the far side (a back face, its
// normal along the ray); it is then cast again shifted by a micrometre.
std::optional<RayHit> front_hit(const TriangleBvh& bvh, const MeshArrays& mesh,
                                const Eigen::Vector3d& o, const Eigen::Vector3d& dir) {
    const Eigen::Vector3d side1 = dir.unitOrthogonal(), side2 = dir.cross(side1);
    for (int attempt = 0; attempt < 4; ++attempt) {
        const double s = 1e-3 * attempt;
        const Eigen::Vector3d from = o + s * (attempt % 2 ? side1 : side2);
        const auto hit = bvh.intersect(from, dir);
        if (!hit) return std::nullopt;
        const auto& t = mesh.triangles[hit->triangle];
        const Eigen::Vector3d n = (mesh.positions[t[1]] - mesh.positions[t[0]])
                                      .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
        if (n.dot(dir) < 0.0) return hit;
    }
    return std::nullopt;
}

// The first hits of rays parallel to the axis coming from the occlusal side, for many rays: the
// faces facing occlusally (the only ones such a ray can meet first on a closed mesh) binned in a
// grid over the plane ⊥ axis; a ray's hit is the highest face over its point. O(F) to build, far
// cheaper than a BVH over the whole prepared mesh, which the evaluation would build anew for every
// preparation.
class HeightField {
  public:
    HeightField(const MeshArrays& m, const Axis& axis, const Eigen::Vector3d& e1,
                const Eigen::Vector3d& e2, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                double cell)
        : m_(m), o_(axis.origin), e1_(e1), e2_(e2), a_(axis.direction), lo_(lo), cell_(cell) {
        nx_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / cell)) + 1);
        ny_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / cell)) + 1);
        std::vector<std::array<int, 4>> boxes;  // cell range per kept face
        std::vector<std::uint32_t> kept;
        offset_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
        for (std::uint32_t f = 0; f < m.triangles.size(); ++f) {
            const auto& t = m.triangles[f];
            const Eigen::Vector3d n = (m.positions[t[1]] - m.positions[t[0]])
                                          .cross(m.positions[t[2]] - m.positions[t[0]]);
            if (!(n.dot(a_) > 0.0)) continue;
            Eigen::Vector2d bl = uv(m.positions[t[0]]), bh = bl;
            for (int c = 1; c < 3; ++c) {
                bl = bl.cwiseMin(uv(m.positions[t[c]]));
                bh = bh.cwiseMax(uv(m.positions[t[c]]));
            }
            const int x0 = std::max(0, static_cast<int>(std::floor((bl.x() - lo_.x()) / cell_)));
            const int y0 = std::max(0, static_cast<int>(std::floor((bl.y() - lo_.y()) / cell_)));
            const int x1 =
                std::min(nx_ - 1, static_cast<int>(std::floor((bh.x() - lo_.x()) / cell_)));
            const int y1 =
                std::min(ny_ - 1, static_cast<int>(std::floor((bh.y() - lo_.y()) / cell_)));
            if (x0 > x1 || y0 > y1) continue;
            kept.push_back(f);
            boxes.push_back({x0, y0, x1, y1});
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) ++offset_[static_cast<std::size_t>(y) * nx_ + x + 1];
        }
        for (std::size_t i = 1; i < offset_.size(); ++i) offset_[i] += offset_[i - 1];
        faces_.resize(offset_.back());
        std::vector<std::uint32_t> fill(offset_.begin(), offset_.end() - 1);
        for (std::size_t k = 0; k < kept.size(); ++k)
            for (int y = boxes[k][1]; y <= boxes[k][3]; ++y)
                for (int x = boxes[k][0]; x <= boxes[k][2]; ++x)
                    faces_[fill[static_cast<std::size_t>(y) * nx_ + x]++] = kept[k];
    }

    /// The highest occlusally facing surface point over `xy`, or nullopt.
    std::optional<Eigen::Vector3d> top(const Eigen::Vector2d& xy) const {
        const int x = static_cast<int>(std::floor((xy.x() - lo_.x()) / cell_));
        const int y = static_cast<int>(std::floor((xy.y() - lo_.y()) / cell_));
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return std::nullopt;
        const std::size_t c = static_cast<std::size_t>(y) * nx_ + x;
        double best = -std::numeric_limits<double>::infinity();
        for (std::uint32_t k = offset_[c]; k < offset_[c + 1]; ++k) {
            const auto& t = m_.triangles[faces_[k]];
            const Eigen::Vector2d p0 = uv(m_.positions[t[0]]), p1 = uv(m_.positions[t[1]]),
                                  p2 = uv(m_.positions[t[2]]);
            const double det = (p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x();
            if (!(std::abs(det) > 0.0)) continue;
            const Eigen::Vector2d d = xy - p0;
            const double b1 = (d.x() * (p2 - p0).y() - d.y() * (p2 - p0).x()) / det;
            const double b2 = ((p1 - p0).x() * d.y() - (p1 - p0).y() * d.x()) / det;
            constexpr double kEdge =
                -1e-12;  // inclusive, so a ray through an edge or a vertex is never lost
            if (b1 < kEdge || b2 < kEdge || 1.0 - b1 - b2 < kEdge) continue;
            const double h = (1.0 - b1 - b2) * height(m_.positions[t[0]]) +
                             b1 * height(m_.positions[t[1]]) + b2 * height(m_.positions[t[2]]);
            best = std::max(best, h);
        }
        if (!std::isfinite(best)) return std::nullopt;
        return o_ + xy.x() * e1_ + xy.y() * e2_ + best * a_;
    }

  private:
    Eigen::Vector2d uv(const Eigen::Vector3d& p) const {
        return {(p - o_).dot(e1_), (p - o_).dot(e2_)};
    }
    double height(const Eigen::Vector3d& p) const { return (p - o_).dot(a_); }

    const MeshArrays& m_;
    Eigen::Vector3d o_, e1_, e2_, a_;
    Eigen::Vector2d lo_;
    double cell_;
    int nx_ = 1, ny_ = 1;
    std::vector<std::uint32_t> offset_, faces_;
};

std::vector<OcclusalSample> sample_occlusal(
    const Evaluation& ev, const std::vector<Eigen::Vector3d>& region, const MarginOutline& outline,
    const SurfaceDistance& original, const MeshArrays& after, double spacing_mm, double inset_mm) {
    std::vector<Eigen::Vector2d> poly;
    for (const auto& p : region) poly.push_back(outline.project(p));
    std::vector<OcclusalSample> out;
    if (poly.size() < 6) return out;
    Eigen::Vector2d lo = poly[0], hi = poly[0];
    for (const auto& p : poly) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d& a = ev.axis.direction;
    double top = -std::numeric_limits<double>::infinity();
    for (const auto& v : original.mesh().positions)
        top = std::max(top, (v - ev.axis.origin).dot(a));
    top += 1.0;
    const double h = spacing_mm;
    const HeightField prepared(after, ev.axis, outline.e1(), outline.e2(), lo, hi,
                               std::max(h, 0.1));
    for (long iy = static_cast<long>(std::ceil(lo.y() / h)); iy * h <= hi.y(); ++iy)
        for (long ix = static_cast<long>(std::ceil(lo.x() / h)); ix * h <= hi.x(); ++ix) {
            const Eigen::Vector2d xy(ix * h, iy * h);
            if (!inside_polygon(poly, xy, inset_mm)) continue;
            const Eigen::Vector3d o =
                ev.axis.origin + xy.x() * outline.e1() + xy.y() * outline.e2() + top * a;
            const auto hb = front_hit(original.bvh(), original.mesh(), o, -a);
            const auto ha = prepared.top(xy);
            if (!hb || !ha) continue;
            OcclusalSample s;
            s.original = hb->point;
            s.prepared = *ha;
            s.depth_mm = (s.original - s.prepared).dot(a);
            const auto c = original.bvh().closest_point(s.prepared);
            s.thickness_mm = c ? c->distance : 0.0;
            out.push_back(s);
        }
    return out;
}

// ---------------------------------------------------------------------------------------------
// [SECTION] maps, pulp, continuity
// ---------------------------------------------------------------------------------------------

void compute_maps(Evaluation& ev, const PreparedRegion& region, const MeshArrays& after) {
    EvaluationMaps& m = ev.maps;
    const std::size_t nv = after.positions.size();
    m.reduction_thickness_mm.resize(nv);
    for (std::size_t v = 0; v < nv; ++v)
        m.reduction_thickness_mm[v] = -region.signed_distance_mm[v];
    m.changed = region.changed;
    m.draft_rad.assign(nv, 0.0);
    m.undercut_mm.assign(nv, 0.0);
    std::vector<double> changed_thickness;
    const Eigen::Vector3d& a = ev.axis.direction;
    const auto normals = area_weighted_vertex_normals(after.positions, after.triangles);
    // Occluders: a ray along +axis from outside first meets a face that faces away from the axis
    // (n·a < 0), so only the prepared faces facing down can hide a point; a preparation without
    // them has no undercut and casts no ray.
    MeshArrays occluders;
    occluders.positions = after.positions;
    for (const auto& t : after.triangles) {
        if (!(region.changed[t[0]] || region.changed[t[1]] || region.changed[t[2]])) continue;
        const Eigen::Vector3d n = (after.positions[t[1]] - after.positions[t[0]])
                                      .cross(after.positions[t[2]] - after.positions[t[0]]);
        if (n.dot(a) < 0.0) occluders.triangles.push_back(t);
    }
    const std::optional<TriangleBvh> occluder_bvh =
        occluders.triangles.empty() ? std::nullopt
                                    : std::optional<TriangleBvh>(TriangleBvh(occluders));
    constexpr double kLift = 1e-3;  // mm off the surface, so a ray does not hit its own face
    constexpr double kMaxBlockOut = 2.0;
    constexpr double kStep = 0.05;
    for (std::size_t v = 0; v < nv; ++v) {
        if (!region.changed[v]) continue;
        changed_thickness.push_back(m.reduction_thickness_mm[v]);
        const Eigen::Vector3d& p = after.positions[v];
        const Eigen::Vector3d& n = normals[v];
        m.draft_rad[v] = std::asin(std::clamp(n.dot(a), -1.0, 1.0));
        if (!occluder_bvh) continue;
        auto blocked = [&](const Eigen::Vector3d& from) {
            return occluder_bvh->intersect(from + kLift * n + kLift * a, a).has_value();
        };
        if (!blocked(p)) continue;
        Eigen::Vector3d hdir = n - n.dot(a) * a;
        if (hdir.norm() < 1e-6) {
            const Eigen::Vector3d r = p - ev.axis.origin;
            hdir = r - r.dot(a) * a;
        }
        if (hdir.norm() < 1e-9) continue;
        hdir.normalize();
        double lo = 0.0, hi = kMaxBlockOut;
        bool escaped = false;
        for (double s = kStep; s <= kMaxBlockOut + 1e-12; s += kStep) {
            if (!blocked(p + s * hdir)) {
                lo = s - kStep;
                hi = s;
                escaped = true;
                break;
            }
        }
        if (escaped)
            for (int it = 0; it < 6; ++it) {
                const double mid = 0.5 * (lo + hi);
                (blocked(p + mid * hdir) ? lo : hi) = mid;
            }
        m.undercut_mm[v] = escaped ? hi : kMaxBlockOut;
    }
    m.thickness = summarize(changed_thickness);
    for (const auto& t : after.triangles) {
        int k = 0;
        for (int c = 0; c < 3; ++c) k += m.undercut_mm[t[c]] > 0.0;
        if (k == 0) continue;
        const double area = 0.5 * (after.positions[t[1]] - after.positions[t[0]])
                                      .cross(after.positions[t[2]] - after.positions[t[0]])
                                      .norm();
        m.undercut_area_mm2 += area * k / 3.0;
    }
    for (double u : m.undercut_mm) m.max_undercut_mm = std::max(m.max_undercut_mm, u);
}

PulpStats pulp_distance(const MeshArrays& after, const std::vector<char>& changed,
                        const TriangleBvh& pulp_bvh, const MeshArrays& pulp) {
    PulpStats s;
    s.min_distance_mm = std::numeric_limits<double>::infinity();
    for (std::size_t v = 0; v < after.positions.size(); ++v) {
        if (!changed[v]) continue;
        const auto c = pulp_bvh.closest_point(after.positions[v]);
        if (!c) continue;
        const auto& t = pulp.triangles[c->triangle];
        const Eigen::Vector3d fn = (pulp.positions[t[1]] - pulp.positions[t[0]])
                                       .cross(pulp.positions[t[2]] - pulp.positions[t[0]]);
        const bool inside = (after.positions[v] - c->point).dot(fn) < 0.0;
        const double d = inside ? -c->distance : c->distance;
        if (d < s.min_distance_mm) {
            s.min_distance_mm = d;
            s.prepared_point = after.positions[v];
            s.pulp_point = c->point;
        }
    }
    s.exposed = s.min_distance_mm < 0.0;
    return s;
}

MarginContinuity continuity_of(const Evaluation& ev, const PreparedRegion& region, double step) {
    MarginContinuity c;
    c.outer_loops = static_cast<int>(region.border_loops.size());
    c.outer_length_mm = region.border_lengths_mm.empty() ? 0.0 : region.border_lengths_mm[0];
    const int n = static_cast<int>(ev.sections.size());
    c.sections_total = n;
    std::vector<int> valid;
    for (int k = 0; k < n; ++k)
        if (ev.sections[k].valid) valid.push_back(k);
    c.sections_valid = static_cast<int>(valid.size());
    c.inner_closed = c.sections_valid == n && n > 0;
    if (valid.empty()) {
        c.largest_gap_rad = 2.0 * std::numbers::pi;
        return c;
    }
    const Eigen::Vector3d& a = ev.axis.direction;
    for (std::size_t i = 0; i < valid.size(); ++i) {
        const int k0 = valid[i], k1 = valid[(i + 1) % valid.size()];
        const int gap = valid.size() == 1 ? n : wrap(k1 - k0, n);
        c.largest_gap_rad = std::max(c.largest_gap_rad, gap * step);
        if (valid.size() == 1) break;
        const auto& s0 = ev.sections[k0];
        const auto& s1 = ev.sections[k1];
        const Eigen::Vector3d i0 = s0.to_world(s0.inner_turning),
                              i1 = s1.to_world(s1.inner_turning);
        const Eigen::Vector3d o0 = s0.to_world(s0.outer_margin), o1 = s1.to_world(s1.outer_margin);
        c.largest_inner_jump_mm = std::max(c.largest_inner_jump_mm, (i1 - i0).norm());
        c.largest_inner_step_mm = std::max(c.largest_inner_step_mm, std::abs((i1 - i0).dot(a)));
        c.largest_outer_step_mm = std::max(c.largest_outer_step_mm, std::abs((o1 - o0).dot(a)));
    }
    return c;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// [SECTION] PreparationEvaluator
// ---------------------------------------------------------------------------------------------

struct PreparationEvaluator::Data {
    MeshSlicer original;                        ///< the original's sections
    std::unique_ptr<SurfaceDistance> distance;  ///< distances and rays to the original
    double original_volume = 0.0;
    std::optional<MeshArrays> pulp;
    std::optional<TriangleBvh> pulp_bvh;
};

PreparationEvaluator::PreparationEvaluator() : d_(std::make_unique<Data>()) {}
PreparationEvaluator::PreparationEvaluator(PreparationEvaluator&&) noexcept = default;
PreparationEvaluator& PreparationEvaluator::operator=(PreparationEvaluator&&) noexcept = default;
PreparationEvaluator::~PreparationEvaluator() = default;

Result<PreparationEvaluator> PreparationEvaluator::create(const TriMesh& original,
                                                          const TriMesh* pulp) {
    if (auto ok = check_closed_mesh(original, "original"); !ok) return ok.error();
    PreparationEvaluator e;
    e.d_->original = MeshSlicer(original);
    e.d_->distance = std::make_unique<SurfaceDistance>(e.d_->original.mesh());
    e.d_->original_volume = signed_volume(e.d_->original.mesh());
    if (!(e.d_->original_volume > 0.0))
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: the original mesh encloses no volume (inside-out or degenerate)");
    if (pulp) {
        if (auto ok = check_closed_mesh(*pulp, "pulp"); !ok) return ok.error();
        e.d_->pulp = to_arrays(*pulp);
        e.d_->pulp_bvh.emplace(*e.d_->pulp);
    }
    return e;
}

Result<Evaluation> PreparationEvaluator::evaluate(const TriMesh& after, const EvaluateOptions& opt,
                                                  const Progress& progress) const {
    constexpr double kPi = std::numbers::pi;
    // Options.
    const double step = opt.section_step_rad;
    const int count = step > 0.0 ? static_cast<int>(std::lround(2.0 * kPi / step)) : 0;
    const int per60 = count > 0 ? static_cast<int>(std::lround(count / 6.0)) : 0;
    const int per_circ =
        step > 0.0 ? static_cast<int>(std::lround(opt.circumference_step_rad / step)) : 0;
    if (count < 12 || count > 3600 || std::abs(count * step - 2.0 * kPi) > 1e-9 || count % 6 != 0 ||
        per_circ < 1 || std::abs(per_circ * step - opt.circumference_step_rad) > 1e-9)
        return make_error(ErrorCode::InvalidInput,
                          "evaluate: section_step_rad must divide 60° (at most 30°) and "
                          "circumference_step_rad must "
                          "be a multiple of it");
    if (!(opt.occlusal_spacing_mm >= 0.01) || !(opt.occlusal_inset_mm >= 0.0) ||
        !(opt.outline_chord_mm > 0.0) || opt.max_axis_iterations < 1 ||
        !(opt.unchanged_tolerance_mm >= 0.0))
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: bad options (occlusal spacing ≥ 0.01 mm, inset ≥ 0, chord > 0, "
            "iterations ≥ 1, tolerance ≥ 0)");
    if (auto ok = check_closed_mesh(after, "prepared"); !ok) return ok.error();

    Evaluation ev;
    std::atomic<bool> cancelled{false};
    auto cancel_error = [] { return make_error(ErrorCode::Cancelled, "evaluate: cancelled"); };
    const MeshSlicer after_slicer(after);
    const MeshArrays& A = after_slicer.mesh();

    // 1. Untouched root and outer margin.
    progress.report(0.0, "distances to the original");
    auto region = find_prepared_region(
        after, d_->distance->signed_distances(A.positions, opt.threads, opt.compute_maps),
        opt.unchanged_tolerance_mm);
    if (!region) return region.error();
    if (progress.cancelled()) return cancel_error();
    ev.unchanged_tolerance_mm = region->tolerance_mm;
    const double prepared_volume = signed_volume(A);
    if (!(prepared_volume < 0.995 * d_->original_volume))
        return make_error(
            ErrorCode::InvalidInput,
            "evaluate: the prepared mesh encloses " + std::to_string(prepared_volume) +
                " mm³, not less than the original's " + std::to_string(d_->original_volume) +
                " mm³: a preparation removes material (swapped --before and --after?)");
    for (int v : region->border_loops[0]) ev.outer_margin.push_back(A.positions[v]);
    if (ev.outer_margin.size() < 8)
        return make_error(ErrorCode::InvalidInput, "evaluate: the outer margin has only " +
                                                       std::to_string(ev.outer_margin.size()) +
                                                       " vertices");
    const Eigen::Vector3d hint = region->prepared_centroid;

    // 2. Axis.
    Axis axis;
    if (opt.axis) {
        axis = *opt.axis;
        if (!axis.origin.allFinite() || !axis.direction.allFinite() ||
            !(axis.direction.norm() > 1e-12))
            return make_error(ErrorCode::InvalidInput,
                              "evaluate: the given axis has a zero or non-finite direction");
        axis.direction.normalize();
        if ((hint - axis.origin).dot(axis.direction) < 0.0) {
            axis.direction = -axis.direction;
            ev.report.warn(
                "the given axis pointed away from the preparation; it was reversed to point "
                "occlusally");
        }
        ev.axis_source = AxisSource::Given;
    } else if (opt.inner_margin) {
        auto a = axis_from_shoulder_margin(*opt.inner_margin, hint);
        if (!a) return Error{a.error().code, "evaluate: manual inner margin: " + a.error().message};
        axis = *a;
        ev.axis_source = AxisSource::ManualMargin;
    } else {
        auto a = axis_from_shoulder_margin(ev.outer_margin, hint);
        if (!a) return Error{a.error().code, "evaluate: outer margin: " + a.error().message};
        axis = *a;
        ev.axis_source = AxisSource::InnerMargin;
    }

    // 3. Sections (iterating the axis on the inner margin when it is not given).
    progress.report(0.2, "sections");
    // `stride` > 1: every stride-th section only (the axis iteration's coarse passes).
    auto run_sections = [&](const Axis& ax, Eigen::Vector3d& e1, int stride) {
        e1 = reference_direction(ax.direction, opt.reference_direction);
        const MarginOutline outline(ev.outer_margin, ax, e1);
        double lowest = std::numeric_limits<double>::infinity();
        for (const auto& p : ev.outer_margin)
            lowest = std::min(lowest, (p - ax.origin).dot(ax.direction));
        const Eigen::Vector3d e2 = ax.direction.cross(e1);
        const AngularFaceIndex after_band(
            after_slicer.mesh(), crown_band(after_slicer.mesh(), ax, lowest - 2.5), ax, e1, e2);
        const AngularFaceIndex original_band(
            d_->original.mesh(), crown_band(d_->original.mesh(), ax, lowest - 2.5), ax, e1, e2);
        const SectionContext cx{after_slicer,
                                d_->original,
                                region->distance_mm,
                                region->tolerance_mm,
                                region->noise_sigma_mm,
                                ax,
                                outline,
                                opt,
                                &after_band,
                                &original_band};
        return compute_sections(cx, count / stride, step * stride, progress, cancelled);
    };
    // The next axis from the inner turning points, and how far it turns and moves from `ax`.
    auto next_axis = [&](const std::vector<ShoulderSection>& secs, const Axis& ax, double& turn,
                         double& moved) -> std::optional<Axis> {
        std::vector<Eigen::Vector3d> inner;
        for (const auto& s : secs)
            if (s.valid) inner.push_back(s.to_world(s.inner_turning));
        if (inner.size() < std::max<std::size_t>(8, secs.size() / 2)) return std::nullopt;
        auto next = axis_from_shoulder_margin(inner, hint);
        if (!next) return std::nullopt;
        turn = angle_between(next->direction, ax.direction);
        const Eigen::Vector3d shift = next->origin - ax.origin;
        moved = (shift - shift.dot(ax.direction) * ax.direction).norm();
        return *next;
    };
    Eigen::Vector3d e1;
    std::vector<ShoulderSection> sections;
    ev.axis_iterations = 0;
    if (ev.axis_source == AxisSource::InnerMargin) {
        // Settle the axis on every other section (the inner margin's vector area hardly changes
        // with the sampling), then measure once on all of them.
        const int stride = count >= 48 ? 2 : 1;
        while (!cancelled && ev.axis_iterations < opt.max_axis_iterations) {
            sections = run_sections(axis, e1, stride);
            ++ev.axis_iterations;
            double turn = 0.0, moved = 0.0;
            auto next = next_axis(sections, axis, turn, moved);
            if (!next) break;
            ev.axis_change_rad = turn;
            if (turn < opt.axis_tolerance_rad && moved < 0.01)
                break;  // 10 µm: no measurable effect
            axis = *next;
        }
        if (ev.axis_iterations >= opt.max_axis_iterations &&
            ev.axis_change_rad >= opt.axis_tolerance_rad)
            ev.report.warn("the axis had not settled after " + std::to_string(ev.axis_iterations) +
                           " section passes (last change " +
                           std::to_string(ev.axis_change_rad * 180.0 / kPi) + "°)");
    }
    if (!cancelled && (sections.size() != static_cast<std::size_t>(count))) {
        sections = run_sections(axis, e1, 1);
        ++ev.axis_iterations;
    }
    if (cancelled) return cancel_error();
    ev.axis = axis;
    ev.reference_direction = e1;
    ev.sections = std::move(sections);
    int valid = 0;
    std::vector<Eigen::Vector3d> occlusal_region;  // where the occlusal surface proper begins
    for (const auto& s : ev.sections) {
        if (!s.valid) continue;
        ++valid;
        ev.inner_margin.push_back(s.to_world(s.inner_turning));
        ev.occlusal_boundary.push_back(s.to_world(s.occlusal_boundary));
        occlusal_region.push_back(s.to_world(s.occlusal_start));
    }
    if (valid < std::max(6, count / 3)) {
        std::string why;
        for (const auto& s : ev.sections)
            if (!s.valid && !s.note.empty()) {
                why = s.note;
                break;
            }
        return make_error(ErrorCode::NotFound,
                          "evaluate: a shoulder was recognised in only " + std::to_string(valid) +
                              " of " + std::to_string(count) + " sections (" + why +
                              "); is this a full-crown preparation with a shoulder?");
    }
    if (valid < count)
        ev.report.warn(std::to_string(count - valid) + " of " + std::to_string(count) +
                       " sections found no shoulder; the statistics leave them out");

    // Paper sections (0°, 60°, 120° and the opposite sides) and the whole circumference.
    const DesignValues design = opt.design.value_or(DesignValues{});
    const int half = count / 2;
    std::vector<double> widths, convergences;
    for (int j = 0; j < 3; ++j) {
        const int k = j * per60, o = k + half;
        ev.paper_sections.push_back(k);
        ev.paper_sections.push_back(o);
        const auto& s = ev.sections[k];
        const auto& t = ev.sections[o];
        if (s.valid) widths.push_back(s.shoulder_width_mm);
        if (t.valid) widths.push_back(t.shoulder_width_mm);
        if (s.valid && t.valid)
            convergences.push_back(s.wall_angle_rad + t.wall_angle_rad);
        else
            ev.report.warn("paper section " + std::to_string(j * 60) + "° has no shoulder on " +
                           (s.valid ? "the opposite side" : "this side") +
                           "; its values are left out");
        for (int idx : {k, o})
            if (ev.sections[idx].valid && sharp_corner(ev.sections[idx].outline_turn_rad))
                ev.report.warn("paper section at " +
                               std::to_string(static_cast<int>(std::lround(
                                   ev.sections[idx].angle_rad * 180.0 / std::numbers::pi))) +
                               "° lies at a sharp outline corner: its width and wall angle "
                               "depend on the exact section direction");
    }
    ev.shoulder_width = make_stats(widths, design.shoulder_width_mm);
    ev.convergence = make_stats(convergences, design.convergence_rad);
    std::vector<double> cw, cc, ca;
    for (int k = 0; k < count; k += per_circ) {
        ev.circumference_sections.push_back(k);
        const auto& s = ev.sections[k];
        if (!s.valid) continue;
        cw.push_back(s.shoulder_width_mm);
        ca.push_back(s.wall_angle_rad);
        if (k < half && ev.sections[k + half].valid)
            cc.push_back(s.wall_angle_rad + ev.sections[k + half].wall_angle_rad);
    }
    ev.circumference_shoulder_width = make_stats(cw, design.shoulder_width_mm);
    ev.circumference_convergence = make_stats(cc, design.convergence_rad);
    ev.circumference_wall_angle =
        make_stats(ca, design.convergence_rad ? std::optional<double>(0.5 * *design.convergence_rad)
                                              : std::nullopt);

    // 4. Occlusal reduction.
    progress.report(0.6, "occlusal depth");
    if (progress.cancelled()) return cancel_error();
    const MarginOutline outline(ev.outer_margin, ev.axis, e1);
    // A small occlusal table (a premolar under a 2 mm reduction and a 1 mm shoulder) may hold
    // no grid point at the inset: a finer grid, then half the inset (never 0: samples on the
    // rounded line angle would read the wall's depth), until a few samples are found.
    constexpr int kMinOcclusalSamples = 5;
    const std::array<std::array<double, 2>, 4> kRetry{
        {{1.0, 1.0}, {0.5, 1.0}, {0.5, 0.5}, {0.25, 0.5}}};  // spacing, inset factors
    for (const auto& f : kRetry) {
        ev.occlusal_samples =
            sample_occlusal(ev, occlusal_region, outline, *d_->distance, A,
                            f[0] * opt.occlusal_spacing_mm, f[1] * opt.occlusal_inset_mm);
        if (ev.occlusal_samples.size() >= kMinOcclusalSamples) {
            if (f[0] != 1.0 || f[1] != 1.0) {
                char buf[160];
                std::snprintf(buf, sizeof buf,
                              "small occlusal surface: samples every %.3f mm, %.3f mm inside "
                              "its boundary",
                              f[0] * opt.occlusal_spacing_mm, f[1] * opt.occlusal_inset_mm);
                ev.report.warn(buf);
            }
            break;
        }
    }
    if (ev.occlusal_samples.empty())
        return make_error(
            ErrorCode::NotFound,
            "evaluate: no occlusal sample: the occlusal boundary encloses no grid point " +
                std::to_string(0.5 * opt.occlusal_inset_mm) + " mm inside it");
    std::vector<double> depths;
    for (const auto& s : ev.occlusal_samples) depths.push_back(s.depth_mm);
    ev.occlusal_reduction = make_stats(depths, design.occlusal_reduction_mm);

    // 5. Beyond the paper.
    progress.report(0.75, "maps");
    if (progress.cancelled()) return cancel_error();
    if (opt.compute_maps) compute_maps(ev, *region, A);
    if (d_->pulp) ev.pulp = pulp_distance(A, region->changed, *d_->pulp_bvh, *d_->pulp);
    ev.continuity = continuity_of(ev, *region, step);
    if (ev.continuity.outer_loops > 1)
        ev.report.warn("the prepared region has " + std::to_string(ev.continuity.outer_loops) +
                       " borders with the untouched surface; the longest is taken as the margin");
    ev.volume.original_mm3 = d_->original_volume;
    ev.volume.prepared_mm3 = prepared_volume;
    ev.volume.removed_mm3 = ev.volume.original_mm3 - ev.volume.prepared_mm3;
    ev.volume.remaining_fraction = ev.volume.prepared_mm3 / ev.volume.original_mm3;
    progress.report(1.0, "done");
    return ev;
}

Result<Evaluation> evaluate_preparation(const TriMesh& original, const TriMesh& prepared,
                                        const EvaluateOptions& options, const TriMesh* pulp,
                                        const Progress& progress) {
    auto e = PreparationEvaluator::create(original, pulp);
    if (!e) return e.error();
    return e->evaluate(prepared, options, progress);
}

}  // namespace crownprep::geo
