#pragma once
// Test-only helpers for the preparation design: analytic teeth with known answers, real-crown
// loading with a planar test margin, and the independent evaluation (paper: "Parameter
// evaluation of full crown preparation", Fig 9): occlusal depth by rays along the axis from
// uniform samples of the prepared occlusal surface to the original, shoulder width and
// convergence from sections perpendicular to the margin outline with lines fitted to the wall,
// and the validity checks (closed, manifold, oriented, free of self-intersections, inside the
// original). None of this shares code with the design's construction; it only reads the
// design's mesh, its region labels and its margin loop.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <unordered_map>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/mesh.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_ops/self_intersections.h"
#include "geometry/prep/preparation_designer.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::testing::prep {

using geo::MeshArrays;
using geo::PrepRegion;
using geo::TriMesh;
using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;

// ---------------------------------------------------------------------------------------------
// Analytic teeth
// ---------------------------------------------------------------------------------------------

/// A closed "tooth": a prism over a star-shaped outline, flat bottom at z = -6, vertical wall up to
/// z_top (a multiple of 0.25), and a dome z = z_top + 2·(1 - t²) over the outline scaled by t.
/// Outlines: a circle of radius 5, a rounded rectangle 11 × 9 with 2 mm corner arcs (straight
/// sides and arcs: its normal is exact wherever the design's ±0.5 mm window stays on one piece),
/// and a superellipse |x/5.5|⁴ + |y/4.5|⁴ = 1 (curvature varying everywhere), all times `scale`.
/// The margin is the vertex ring at z = 0 on the wall; the axis is +z through the origin.
struct AnalyticTooth {
    TriMesh mesh;
    std::vector<V3> margin;   ///< the z = 0 ring (mesh vertices)
    std::vector<V2> normal;   ///< the exact outline normal at each margin point
    std::vector<char> exact;  ///< where the outline is one circle or line within ±0.55 mm
    geo::Axis axis;
};

enum class AnalyticOutline { Circle, RoundedRect, Superellipse };

inline AnalyticTooth analytic_tooth(AnalyticOutline shape, int segments = 256, double scale = 1.0,
                                    double z_top = 3.0) {
    const double pi = std::numbers::pi;
    // Outline point and exact outward normal at parameter u in [0, 1) (arc length for the circle
    // and the rectangle; the angle for the superellipse, resampled below).
    const double ra = 5.5 * scale, rb = 4.5 * scale, rc = 2.0 * scale;
    const double sides[4] = {2 * (rb - rc), 2 * (ra - rc), 2 * (rb - rc), 2 * (ra - rc)};
    const double arc = 0.5 * pi * rc;
    const double perimeter = 2 * sides[0] + 2 * sides[1] + 4 * arc;
    std::vector<double> breaks;  // piece boundaries of the rectangle, in arc length from (ra, 0)
    {
        double acc = 0.5 * sides[0];
        for (int k = 0; k < 4; ++k) {
            breaks.push_back(acc);
            acc += arc;
            breaks.push_back(acc);
            acc += sides[(k + 1) % 4];
        }
    }
    auto outline = [&](double u, V2& n) {
        if (shape == AnalyticOutline::Circle) {
            n = V2(std::cos(2 * pi * u), std::sin(2 * pi * u));
            return V2(5.0 * scale * n);
        }
        if (shape == AnalyticOutline::RoundedRect) {
            double s = u * perimeter + 0.5 * sides[0];  // from the lower end of the right side
            if (s >= perimeter) s -= perimeter;
            const V2 centres[4] = {V2(ra - rc, rb - rc), V2(-(ra - rc), rb - rc),
                                   V2(-(ra - rc), -(rb - rc)), V2(ra - rc, -(rb - rc))};
            const V2 starts[4] = {V2(ra, -(rb - rc)), V2(ra - rc, rb), V2(-ra, rb - rc),
                                  V2(-(ra - rc), -rb)};
            const V2 dirs[4] = {V2(0, 1), V2(-1, 0), V2(0, -1), V2(1, 0)};
            for (int k = 0; k < 4; ++k) {
                if (s <= sides[k]) {
                    n = V2(dirs[k].y(), -dirs[k].x());
                    return V2(starts[k] + s * dirs[k]);
                }
                s -= sides[k];
                if (s <= arc || k == 3) {
                    const double a = 0.5 * pi * k + std::min(s, arc) / rc;
                    n = V2(std::cos(a), std::sin(a));
                    return V2(centres[k] + rc * n);
                }
                s -= arc;
            }
            n = V2(1, 0);
            return V2(ra, 0);
        }
        // Superellipse |x/a|^p + |y/b|^p = 1 by the angle parameter: x = a·sgn(c)|c|^(2/p).
        const double p = 4.0, th = 2 * pi * u;
        const double c = std::cos(th), s = std::sin(th);
        const double x = ra * std::copysign(std::pow(std::abs(c), 2.0 / p), c);
        const double y = rb * std::copysign(std::pow(std::abs(s), 2.0 / p), s);
        const V2 g(p * std::pow(std::abs(x / ra), p - 1) * (x >= 0 ? 1 : -1) / ra,
                   p * std::pow(std::abs(y / rb), p - 1) * (y >= 0 ? 1 : -1) / rb);
        n = g.normalized();
        return V2(x, y);
    };
    AnalyticTooth t;
    MeshArrays s;
    const int nt = segments;
    std::vector<V2> ring(nt), normals(nt);
    std::vector<char> exact(nt, 1);
    if (shape == AnalyticOutline::Superellipse) {
        // Equal arc length along the outline (the angle parameter crowds a superellipse's points).
        const int dense = 200000;
        std::vector<double> cum(dense + 1, 0.0);
        V2 n0, prev = outline(0.0, n0);
        for (int k = 1; k <= dense; ++k) {
            const V2 q = outline(static_cast<double>(k) / dense, n0);
            cum[k] = cum[k - 1] + (q - prev).norm();
            prev = q;
        }
        int k = 0;
        for (int j = 0; j < nt; ++j) {
            const double target = cum[dense] * j / nt;
            while (k < dense && cum[k + 1] < target) ++k;
            const double f = cum[k + 1] > cum[k] ? (target - cum[k]) / (cum[k + 1] - cum[k]) : 0.0;
            ring[j] = outline((k + f) / dense, normals[j]);
            exact[j] = 0;
        }
    } else {
        for (int j = 0; j < nt; ++j) {
            ring[j] = outline(static_cast<double>(j) / nt, normals[j]);
            if (shape == AnalyticOutline::RoundedRect) {
                const double arc_s = perimeter * j / nt;
                for (double b : breaks) {
                    const double d = std::abs(std::remainder(arc_s - b, perimeter));
                    if (d < 0.55) exact[j] = 0;
                }
            }
        }
    }
    // Profile rows (fraction of the outline, z): bottom centre, bottom ring, wall rings, dome.
    std::vector<std::pair<double, double>> rows;
    // Wall rings every 0.25 mm from the bottom (z = -6 is ring 0, z = 0 ring 24) to z_top.
    const double z_bottom = -6.0, dome = 2.0;
    const int n_wall = static_cast<int>(std::round((z_top - z_bottom) / 0.25));
    for (int k = 0; k <= n_wall; ++k) rows.emplace_back(1.0, z_bottom + 0.25 * k);
    const int kd = 40;
    for (int k = 1; k < kd; ++k) {
        const double f = 1.0 - static_cast<double>(k) / kd;
        rows.emplace_back(f, z_top + dome * (1.0 - f * f));
    }
    s.positions.push_back({0, 0, z_bottom});  // 0: bottom centre
    for (const auto& [f, z] : rows)
        for (int j = 0; j < nt; ++j) s.positions.push_back({f * ring[j].x(), f * ring[j].y(), z});
    s.positions.push_back({0, 0, z_top + dome});  // apex
    const auto apex = static_cast<std::uint32_t>(s.positions.size() - 1);
    auto id = [&](std::size_t row, int j) {
        return static_cast<std::uint32_t>(1 + row * nt + ((j % nt) + nt) % nt);
    };
    for (int j = 0; j < nt; ++j)
        s.triangles.push_back({0, id(0, j + 1), id(0, j)});  // bottom, facing -z
    for (std::size_t r = 0; r + 1 < rows.size(); ++r)
        for (int j = 0; j < nt; ++j) {
            s.triangles.push_back({id(r, j), id(r, j + 1), id(r + 1, j + 1)});
            s.triangles.push_back({id(r, j), id(r + 1, j + 1), id(r + 1, j)});
        }
    for (int j = 0; j < nt; ++j)
        s.triangles.push_back({id(rows.size() - 1, j), id(rows.size() - 1, j + 1), apex});
    t.mesh = *geo::build_trimesh(s);
    for (int j = 0; j < nt; ++j) {
        t.margin.push_back(s.positions[id(24, j)]);
        t.normal.push_back(normals[j]);
        t.exact.push_back(exact[j]);
    }
    t.axis.origin = V3::Zero();
    t.axis.direction = V3::UnitZ();
    return t;
}

// ---------------------------------------------------------------------------------------------
// Real crowns: a planar margin 1.5 mm above the cervical end
// ---------------------------------------------------------------------------------------------

/// The longest closed loop where the plane p·normal = offset cuts `mesh`, resampled every
/// `spacing_mm` along its length (the points stay on the mesh's triangles).
inline std::vector<V3> plane_section_loop(const MeshArrays& m, const V3& normal, double offset,
                                          double spacing_mm) {
    // Each crossing lies on a mesh edge; key it by the edge.
    auto key = [](std::uint32_t a, std::uint32_t b) {
        if (a > b) std::swap(a, b);
        return (static_cast<std::uint64_t>(a) << 32) | b;
    };
    std::unordered_map<std::uint64_t, V3> point;
    std::unordered_map<std::uint64_t, std::vector<std::uint64_t>> links;
    for (const auto& t : m.triangles) {
        std::vector<std::uint64_t> ends;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t[static_cast<std::size_t>(k)],
                                b = t[static_cast<std::size_t>((k + 1) % 3)];
            const double da = m.positions[a].dot(normal) - offset,
                         db = m.positions[b].dot(normal) - offset;
            if ((da < 0) == (db < 0)) continue;
            const std::uint64_t e = key(a, b);
            point[e] = m.positions[a] + (da / (da - db)) * (m.positions[b] - m.positions[a]);
            ends.push_back(e);
        }
        if (ends.size() == 2) {
            links[ends[0]].push_back(ends[1]);
            links[ends[1]].push_back(ends[0]);
        }
    }
    std::vector<V3> best;
    std::unordered_map<std::uint64_t, char> seen;
    for (const auto& [start, nb] : links) {
        if (seen.count(start)) continue;
        std::vector<V3> loop;
        std::uint64_t prev = start, cur = start;
        while (true) {
            seen[cur] = 1;
            loop.push_back(point[cur]);
            const auto& l = links[cur];
            std::uint64_t nxt = l[0] == prev && l.size() > 1 ? l[1] : l[0];
            if (cur == start && loop.size() == 1) nxt = l[0];
            prev = cur;
            cur = nxt;
            if (cur == start || seen.count(cur)) break;
        }
        if (loop.size() > best.size()) best = loop;
    }
    // Resample by arc length.
    std::vector<V3> out;
    const std::size_t n = best.size();
    if (n < 3) return out;
    double total = 0;
    for (std::size_t i = 0; i < n; ++i) total += (best[(i + 1) % n] - best[i]).norm();
    const int count = std::max(3, static_cast<int>(std::round(total / spacing_mm)));
    const double step = total / count;
    double acc = 0, next = 0;
    for (std::size_t i = 0; i < n && static_cast<int>(out.size()) < count; ++i) {
        const V3 a = best[i], b = best[(i + 1) % n];
        const double len = (b - a).norm();
        while (next <= acc + len && static_cast<int>(out.size()) < count) {
            out.push_back(a + (len > 0 ? (next - acc) / len : 0.0) * (b - a));
            next += step;
        }
        acc += len;
    }
    return out;
}

struct RealCrown {
    TriMesh mesh;
    std::vector<V3> margin;
    geo::Axis axis;
};

/// A closed real crown (+y occlusal) with the test margin 1.5 mm above its cervical end and the
/// axis through the margin's centroid along its vector-area normal
/// (geo::axis_from_shoulder_margin).
inline geo::Result<RealCrown> load_real_crown(const std::filesystem::path& path) {
    auto m = geo::read_mesh(path);
    if (!m) return m.error();
    RealCrown c;
    c.mesh = std::move(*m);
    const MeshArrays a = geo::to_arrays(c.mesh);
    double y_min = 1e300;
    for (const auto& p : a.positions) y_min = std::min(y_min, p.y());
    c.margin = plane_section_loop(a, V3::UnitY(), y_min + 1.5, 0.15);
    auto axis = geo::axis_from_shoulder_margin(c.margin, V3::UnitY(), true);
    if (!axis) return axis.error();
    c.axis = *axis;
    return c;
}

// ---------------------------------------------------------------------------------------------
// Validity
// ---------------------------------------------------------------------------------------------

struct MeshValidity {
    std::size_t open_edges = 0, nonmanifold_edges = 0, misoriented_edges = 0;
    std::size_t dropped_by_openmesh = 0;
    double volume_mm3 = 0.0;
};

inline MeshValidity mesh_validity(const MeshArrays& m) {
    MeshValidity v;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k)
            directed[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}]++;
    for (const auto& [e, c] : directed) {
        if (c > 1) ++v.misoriented_edges;
        const auto it = directed.find({e.second, e.first});
        const int back = it == directed.end() ? 0 : it->second;
        if (e.first < e.second || it == directed.end()) {
            const int total = c + back;
            if (total == 1) ++v.open_edges;
            if (total > 2) ++v.nonmanifold_edges;
        }
    }
    for (const auto& t : m.triangles)
        v.volume_mm3 += m.positions[t[0]].dot(m.positions[t[1]].cross(m.positions[t[2]])) / 6.0;
    geo::MeshBuildStats stats;
    auto tm = geo::build_trimesh(m, nullptr, &stats);
    v.dropped_by_openmesh =
        tm ? stats.degenerate_faces_dropped + stats.nonmanifold_faces_dropped : m.triangles.size();
    return v;
}

/// Is p inside the closed mesh (ray parity along a fixed generic direction)?
inline bool inside_by_parity(const geo::TriangleBvh& bvh, const V3& p) {
    const V3 dir = V3(0.3173, 0.5557, 0.7687).normalized();
    int crossings = 0;
    V3 o = p;
    for (int guard = 0; guard < 64; ++guard) {
        const auto hit = bvh.intersect(o, dir);
        if (!hit) break;
        ++crossings;
        o = hit->point + 1e-7 * dir;
    }
    return crossings % 2 == 1;
}

struct InsideCheck {
    std::size_t crown_vertices = 0;
    std::size_t outside = 0;  ///< crown vertices outside the original (beyond 1e-7 mm)
    double worst_outside_mm = 0.0;
    std::size_t crossing_pairs = 0;  ///< prepared crown triangles crossing the original surface
};

/// Every prepared crown vertex inside or on the original, and no prepared crown triangle (away from
/// the margin, where the two surfaces meet) intersecting the original surface.
inline InsideCheck inside_original(const geo::PreparationDesign& d, const MeshArrays& original) {
    InsideCheck c;
    const geo::TriangleBvh bvh(original);
    std::vector<char> crown(d.mesh.positions.size(), 0), margin(d.mesh.positions.size(), 0);
    for (auto v : d.margin_vertices) margin[v] = 1;
    for (std::size_t f = 0; f < d.mesh.triangles.size(); ++f)
        if (d.face_regions[f] != PrepRegion::Root)
            for (auto v : d.mesh.triangles[f]) crown[v] = 1;
    for (std::size_t v = 0; v < crown.size(); ++v) {
        if (!crown[v] || margin[v]) continue;
        ++c.crown_vertices;
        const V3& p = d.mesh.positions[v];
        const double dist = bvh.closest_point(p)->distance;
        if (dist <= 1e-7) continue;
        if (!inside_by_parity(bvh, p)) {
            ++c.outside;
            c.worst_outside_mm = std::max(c.worst_outside_mm, dist);
        }
    }
    // Crossings: prepared crown triangles without a margin vertex against the original.
    MeshArrays merged = original;
    const auto off = static_cast<std::uint32_t>(merged.positions.size());
    merged.positions.insert(merged.positions.end(), d.mesh.positions.begin(),
                            d.mesh.positions.end());
    const std::size_t first_prep = merged.triangles.size();
    for (std::size_t f = 0; f < d.mesh.triangles.size(); ++f) {
        if (d.face_regions[f] == PrepRegion::Root) continue;
        const auto& t = d.mesh.triangles[f];
        if (margin[t[0]] || margin[t[1]] || margin[t[2]]) continue;
        merged.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    }
    geo::SelfIntersectionOptions opt;
    opt.max_pairs = 1000000;
    auto si = geo::find_self_intersections(merged, opt);
    if (si)
        for (const auto& [a, b] : si->pairs)
            if ((a < first_prep) != (b < first_prep)) ++c.crossing_pairs;
    return c;
}

// ---------------------------------------------------------------------------------------------
// Measurements
// ---------------------------------------------------------------------------------------------

struct ErrorStats {
    double max_abs = 0.0, sum_abs = 0.0;
    std::size_t n = 0;
    void add(double e) {
        max_abs = std::max(max_abs, std::abs(e));
        sum_abs += std::abs(e);
        ++n;
    }
    void merge(const ErrorStats& o) {
        max_abs = std::max(max_abs, o.max_abs);
        sum_abs += o.sum_abs;
        n += o.n;
    }
    double mean() const { return n ? sum_abs / static_cast<double>(n) : 0.0; }
};

/// Occlusal depth: `samples` area-uniform random points on the prepared occlusal region, a ray
/// along the axis from each to the original; error = depth - reduction.
inline ErrorStats occlusal_depth_errors(const geo::PreparationDesign& d,
                                        const geo::TriangleBvh& original, double reduction_mm,
                                        int samples = 2000, unsigned seed = 7) {
    std::vector<std::size_t> occ;
    std::vector<double> cum;
    double total = 0;
    for (std::size_t f = 0; f < d.mesh.triangles.size(); ++f) {
        if (d.face_regions[f] != PrepRegion::Occlusal) continue;
        const auto& t = d.mesh.triangles[f];
        total += 0.5 * (d.mesh.positions[t[1]] - d.mesh.positions[t[0]])
                           .cross(d.mesh.positions[t[2]] - d.mesh.positions[t[0]])
                           .norm();
        occ.push_back(f);
        cum.push_back(total);
    }
    ErrorStats s;
    if (occ.empty()) return s;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const V3 dir = d.axis.direction.normalized();
    for (int i = 0; i < samples; ++i) {
        const double x = U(rng) * total;
        const std::size_t k =
            static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), x) - cum.begin());
        const auto& t = d.mesh.triangles[occ[std::min(k, occ.size() - 1)]];
        double u = U(rng), v = U(rng);
        if (u + v > 1) {
            u = 1 - u;
            v = 1 - v;
        }
        const V3 p = d.mesh.positions[t[0]] +
                     u * (d.mesh.positions[t[1]] - d.mesh.positions[t[0]]) +
                     v * (d.mesh.positions[t[2]] - d.mesh.positions[t[0]]);
        const auto hit = original.intersect(p, dir);
        if (!hit) {
            s.add(1e3);  // no original above a prepared occlusal point: a gross error
            continue;
        }
        s.add(hit->t - reduction_mm);
    }
    return s;
}

struct SectionStats {
    ErrorStats width;        ///< mm, per section
    ErrorStats convergence;  ///< radians: 2 × measured wall lean - total convergence, per section
    ErrorStats opposite_total;  ///< radians: sum of the leans of opposite walls - total convergence
    std::size_t sections_used = 0, sections_skipped = 0;
    /// Not measured: near an outline corner sharper than the preparation's depth.
    std::size_t sections_at_corners = 0;
};

struct SectionOptions {
    int azimuths = 36;
    /// Fit the wall only this far (mm, along the axis) above the shoulder region and below the
    /// occlusal region, so no corner or rounding enters the fit.
    double trim_mm = 0.05;
    double line_angle_radius_mm = 0.0;
    /// When set, sections pass through every `exact_stride`-th margin point where `exact_mask`
    /// allows, along the exact normals (analytic teeth); otherwise at `azimuths` equal steps with
    /// a PCA outline normal.
    const std::vector<V3>* exact_points = nullptr;  ///< margin points (on the design's margin)
    const std::vector<V2>* exact_normals = nullptr;
    const std::vector<char>* exact_mask = nullptr;
    int exact_stride = 8;
    /// Outline corners sharper than this (mm) fold any inward offset as deep as the preparation
    /// (the wall reaches w + 6 mm·tan(c/2) + the line-angle radius inward): the wall there has a
    /// crease. < 0: that depth, from the design's parameters.
    double min_outline_radius_mm = -1.0;
    /// Sections this close (arc length, mm) to such a corner are skipped; < 0: twice the depth.
    double corner_reach_mm = -1.0;
};

/// The wall lean and the virtual-corner width in one vertical section through margin point `M`
/// along the outward horizontal unit `n` (world); false when the section has no clear wall. The
/// section's segments of the axial region, trimmed away from the shoulder and the occlusal
/// surface (and the line-angle rounding), are fitted with a line s = a + b·h by least squares
/// weighted by length; the width is -a (where the line meets the margin's horizontal plane) and
/// the lean atan(-b).
inline bool section_wall(const geo::PreparationDesign& d, const V3& M, const V3& n,
                         const SectionOptions& opt, double& width, double& lean) {
    const V3 z = d.axis.direction.normalized();
    const V3 t = z.cross(n).normalized();  // plane normal
    // How far inward the wall can be from the margin (a 10 mm tall wall at the lean, plus the
    // roundings): keeps the far side of a small tooth out of the section.
    const double reach = d.params.shoulder_width_mm + 0.5 +
                         10.0 * std::tan(0.5 * d.params.convergence_rad) +
                         d.params.line_angle_radius_mm;
    struct Seg {
        V2 a, b;
        PrepRegion region;
    };
    std::vector<Seg> segs;
    for (std::size_t f = 0; f < d.mesh.triangles.size(); ++f) {
        const PrepRegion reg = d.face_regions[f];
        if (reg == PrepRegion::Root) continue;
        const auto& tri = d.mesh.triangles[f];
        V3 p[3];
        double dist[3];
        for (int k = 0; k < 3; ++k) {
            p[k] = d.mesh.positions[tri[static_cast<std::size_t>(k)]];
            dist[k] = (p[k] - M).dot(t);
        }
        std::vector<V3> hits;
        for (int k = 0; k < 3; ++k) {
            if (dist[k] == 0.0) hits.push_back(p[k]);
            const int k1 = (k + 1) % 3;
            if ((dist[k] < 0 && dist[k1] > 0) || (dist[k] > 0 && dist[k1] < 0))
                hits.push_back(p[k] + (dist[k] / (dist[k] - dist[k1])) * (p[k1] - p[k]));
        }
        if (hits.size() < 2) continue;
        auto to_sh = [&](const V3& q) { return V2((q - M).dot(n), (q - M).dot(z)); };
        const V2 a = to_sh(hits[0]), b = to_sh(hits[1]);
        if ((a - b).norm() < 1e-12) continue;
        if (std::max(a.x(), b.x()) < -reach || std::min(a.x(), b.x()) > 0.3 ||
            std::max(a.y(), b.y()) < -0.3)
            continue;
        segs.push_back({a, b, reg});
    }
    double shoulder_top = -1e300, occlusal_bottom = 1e300, axial_top = -1e300;
    for (const Seg& sg : segs) {
        const double top = std::max(sg.a.y(), sg.b.y()), bottom = std::min(sg.a.y(), sg.b.y());
        if (sg.region == PrepRegion::Shoulder) shoulder_top = std::max(shoulder_top, top);
        if (sg.region == PrepRegion::Occlusal) occlusal_bottom = std::min(occlusal_bottom, bottom);
        if (sg.region == PrepRegion::Axial) axial_top = std::max(axial_top, top);
    }
    if (shoulder_top < -1e299 || axial_top < -1e299) return false;
    const double lo = shoulder_top + opt.trim_mm;
    const double hi =
        std::min(axial_top, occlusal_bottom) - opt.trim_mm - 1.2 * opt.line_angle_radius_mm;
    if (hi - lo < 0.2) return false;
    // Weighted least squares over the clipped axial segments (ends and middle, length-weighted).
    double W = 0, Sh = 0, Ss = 0, Shh = 0, Shs = 0;
    for (const Seg& sg : segs) {
        if (sg.region != PrepRegion::Axial) continue;
        V2 a = sg.a, b = sg.b;
        if (a.y() > b.y()) std::swap(a, b);
        if (b.y() < lo || a.y() > hi) continue;
        const double dh = b.y() - a.y();
        auto at = [&](double h) { return dh > 0 ? V2(a + (h - a.y()) / dh * (b - a)) : a; };
        const V2 a2 = a.y() < lo ? at(lo) : a, b2 = b.y() > hi ? at(hi) : b;
        const double len = (b2 - a2).norm();
        if (!(len > 0)) continue;
        for (const V2& q : {a2, V2(0.5 * (a2 + b2)), b2}) {
            const double w = len / 3.0;
            W += w;
            Sh += w * q.y();
            Ss += w * q.x();
            Shh += w * q.y() * q.y();
            Shs += w * q.y() * q.x();
        }
    }
    if (!(W > 0)) return false;
    const double den = W * Shh - Sh * Sh;
    if (!(std::abs(den) > 1e-18)) return false;
    const double b = (W * Shs - Sh * Ss) / den;
    const double a = (Ss - b * Sh) / W;
    width = -a;            // where the wall line meets the margin's horizontal plane
    lean = std::atan(-b);  // inward lean from the axis
    return true;
}

/// Width and convergence in sections perpendicular to the margin outline.
inline SectionStats measure_sections(const geo::PreparationDesign& d,
                                     const SectionOptions& opt = {}) {
    SectionStats st;
    const V3 z = d.axis.direction.normalized();
    V3 ex = (std::abs(z.x()) < 0.9 ? V3::UnitX() : V3::UnitY());
    ex = (ex - ex.dot(z) * z).normalized();
    const V3 ey = z.cross(ex);
    const std::vector<V3>& loop = d.margin_loop;
    const std::size_t n = loop.size();
    auto to2 = [&](const V3& p) {
        return V2((p - d.axis.origin).dot(ex), (p - d.axis.origin).dot(ey));
    };
    std::vector<V2> xy(n);
    for (std::size_t i = 0; i < n; ++i) xy[i] = to2(loop[i]);
    const double w = d.params.shoulder_width_mm, c = d.params.convergence_rad;
    std::vector<double> leans;
    std::vector<char> ok;
    auto one = [&](const V3& M, const V3& nrm) {
        double width = 0, lean = 0;
        if (!section_wall(d, M, nrm, opt, width, lean)) {
            ++st.sections_skipped;
            leans.push_back(0);
            ok.push_back(0);
            return;
        }
        ++st.sections_used;
        st.width.add(width - w);
        st.convergence.add(2 * lean - c);
        leans.push_back(lean);
        ok.push_back(1);
    };
    if (opt.exact_normals && opt.exact_points) {
        for (std::size_t i = 0; i < opt.exact_points->size();
             i += static_cast<std::size_t>(opt.exact_stride)) {
            if (opt.exact_mask && !(*opt.exact_mask)[i]) continue;
            const V2& nn = (*opt.exact_normals)[i];
            // The analytic normal is in the tooth's own frame (z up, the design's axis).
            one((*opt.exact_points)[i], V3(nn.x(), nn.y(), 0.0));
        }
    } else {
        // The outline normal at arc length s: the normal of the least-squares line through the
        // outline (a curve, each piece weighted by its length) within ±0.5 mm of arc length,
        // pointing away from the axis. (The definition of "perpendicular to the outline" for a
        // polyline; the design's header states the same.)
        std::vector<double> cum(n + 1, 0.0);
        for (std::size_t i = 0; i < n; ++i) cum[i + 1] = cum[i] + (xy[(i + 1) % n] - xy[i]).norm();
        const double L = cum[n];
        auto at_arc = [&](double sa) {
            sa = std::fmod(sa, L);
            if (sa < 0) sa += L;
            std::size_t i = static_cast<std::size_t>(std::upper_bound(cum.begin(), cum.end(), sa) -
                                                     cum.begin());
            i = std::min(std::max<std::size_t>(i, 1), n) - 1;
            const double len = cum[i + 1] - cum[i];
            return V2(xy[i] + (len > 0 ? (sa - cum[i]) / len : 0.0) * (xy[(i + 1) % n] - xy[i]));
        };
        auto outline_normal = [&](double s0) {
            // Integrate over the pieces between the window's ends (cut at the vertices inside).
            std::vector<double> cuts{s0 - 0.5, s0 + 0.5};
            for (std::size_t i = 0; i <= n; ++i)
                for (double wrap : {-L, 0.0, L})
                    if (cum[i] + wrap > s0 - 0.5 && cum[i] + wrap < s0 + 0.5)
                        cuts.push_back(cum[i] + wrap);
            std::sort(cuts.begin(), cuts.end());
            double W = 0;
            V2 S1 = V2::Zero();
            Eigen::Matrix2d S2 = Eigen::Matrix2d::Zero();
            const V2 o = at_arc(s0);
            for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
                const V2 p = at_arc(cuts[k]) - o, q = at_arc(cuts[k + 1]) - o;
                const double len = cuts[k + 1] - cuts[k];
                if (!(len > 0)) continue;
                // Second moments of a uniform segment from p to q.
                W += len;
                S1 += len * 0.5 * (p + q);
                S2 += len *
                      (p * p.transpose() + q * q.transpose() +
                       0.5 * (p * q.transpose() + q * p.transpose())) /
                      3.0;
            }
            const V2 mean = S1 / W;
            const Eigen::Matrix2d C = S2 / W - mean * mean.transpose();
            Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
            const V2 tan = es.eigenvectors().col(1);
            V2 nn(tan.y(), -tan.x());
            if (nn.dot(o) < 0) nn = -nn;
            return nn;
        };
        for (int k = 0; k < opt.azimuths; ++k) {
            const double phi = 2 * std::numbers::pi * (k + 0.5) / opt.azimuths;
            const V2 e(std::cos(phi), std::sin(phi));
            // The outermost crossing of the ray from the axis with the margin outline.
            double best_t = -1;
            std::size_t best_i = 0;
            double best_u = 0;
            for (std::size_t i = 0; i < n; ++i) {
                const V2 a = xy[i], b = xy[(i + 1) % n], ab = b - a;
                const double den = e.x() * (-ab.y()) - e.y() * (-ab.x());
                if (std::abs(den) < 1e-15) continue;
                const double tt = (a.x() * (-ab.y()) - a.y() * (-ab.x())) / den;
                const double u = (e.x() * a.y() - e.y() * a.x()) / den;
                if (tt > 0 && u >= 0 && u <= 1 && tt > best_t) {
                    best_t = tt;
                    best_i = i;
                    best_u = u;
                }
            }
            if (best_t < 0) {
                ++st.sections_skipped;
                leans.push_back(0);
                ok.push_back(0);
                continue;
            }
            const V3 M = loop[best_i] + best_u * (loop[(best_i + 1) % n] - loop[best_i]);
            const double s_m = cum[best_i] + best_u * (cum[best_i + 1] - cum[best_i]);
            // Near outline corners sharper than min_outline_radius_mm the prepared wall has a
            // crease (the two sides' walls meet, as in a true offset): within reach of such a
            // corner width and lean perpendicular to the outline are not defined.
            const double depth = d.params.shoulder_width_mm +
                                 6.0 * std::tan(0.5 * d.params.convergence_rad) +
                                 d.params.line_angle_radius_mm + 0.1;
            const double min_radius =
                opt.min_outline_radius_mm >= 0 ? opt.min_outline_radius_mm : depth;
            const double reach = opt.corner_reach_mm >= 0 ? opt.corner_reach_mm : 2.0 * depth;
            bool near_corner = false;
            for (double ds = -reach; ds <= reach + 1e-9 && !near_corner; ds += 0.25) {
                const V2 n_before = outline_normal(s_m + ds - 0.3),
                         n_after = outline_normal(s_m + ds + 0.3);
                const double turn = std::atan2(
                    n_before.x() * n_after.y() - n_before.y() * n_after.x(), n_before.dot(n_after));
                near_corner = turn > 0 && 0.6 / turn < min_radius;
            }
            if (near_corner) {
                ++st.sections_at_corners;
                leans.push_back(0);
                ok.push_back(0);
                continue;
            }
            const V2 nn = outline_normal(s_m);
            one(M, (nn.x() * ex + nn.y() * ey).normalized());
        }
        const int half = opt.azimuths / 2;
        for (int k = 0; k < half; ++k)
            if (ok[static_cast<std::size_t>(k)] && ok[static_cast<std::size_t>(k + half)])
                st.opposite_total.add(leans[static_cast<std::size_t>(k)] +
                                      leans[static_cast<std::size_t>(k + half)] - c);
    }
    return st;
}

}  // namespace crownprep::testing::prep
