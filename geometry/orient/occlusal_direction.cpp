#include "geometry/orient/occlusal_direction.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <unordered_map>

#include "geometry/orient/cusp_tips.h"
#include "geometry/spatial/kd_tree.h"

// [SECTION] surface data: faces, components, boundary loops
// [SECTION] open base
// [SECTION] cusp-tip plane
// [SECTION] estimate_occlusal_direction

namespace crownprep::geo {

const char* to_string(OcclusalCue cue) {
    switch (cue) {
        case OcclusalCue::OpenBase:
            return "open base";
        case OcclusalCue::ArchPlane:
            return "arch plane";
        case OcclusalCue::CuspSide:
            return "cusp side";
    }
    return "?";
}

namespace {

using Vec3 = Eigen::Vector3d;

// ---- [SECTION] surface data ---------------------------------------------------------------------

struct Surface {
    const MeshArrays* mesh = nullptr;
    std::vector<double> face_area;
    std::vector<Vec3> face_centroid;
    std::vector<double> vertex_area;  // a third of the incident faces' areas
    std::vector<int> vertex_component;
    std::vector<int> face_component;
    int components = 0;
    double area = 0.0;
};

int find_root(std::vector<int>& parent, int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
        auto& p = parent[static_cast<std::size_t>(i)];
        p = parent[static_cast<std::size_t>(p)];  // path halving
        i = p;
    }
    return i;
}

Surface make_surface(const MeshArrays& m) {
    Surface s;
    s.mesh = &m;
    const std::size_t nv = m.num_vertices(), nf = m.num_triangles();
    s.face_area.resize(nf);
    s.face_centroid.resize(nf);
    s.vertex_area.assign(nv, 0.0);
    std::vector<int> parent(nv);
    std::iota(parent.begin(), parent.end(), 0);
    for (std::size_t f = 0; f < nf; ++f) {
        const auto& t = m.triangles[f];
        const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
        const double area = 0.5 * (b - a).cross(c - a).norm();
        s.face_area[f] = area;
        s.face_centroid[f] = (a + b + c) / 3.0;
        s.area += area;
        for (auto v : t) s.vertex_area[v] += area / 3.0;
        const int r0 = find_root(parent, static_cast<int>(t[0]));
        for (int k = 1; k < 3; ++k) {
            const int rk = find_root(parent, static_cast<int>(t[static_cast<std::size_t>(k)]));
            if (rk != r0) parent[static_cast<std::size_t>(rk)] = r0;
        }
    }
    // Number the components of vertices that carry faces; isolated vertices get -1.
    std::vector<int> label(nv, -1);
    s.vertex_component.assign(nv, -1);
    for (std::size_t f = 0; f < nf; ++f)
        for (auto v : m.triangles[f]) {
            const auto r = static_cast<std::size_t>(find_root(parent, static_cast<int>(v)));
            if (label[r] < 0) label[r] = s.components++;
            s.vertex_component[v] = label[r];
        }
    s.face_component.resize(nf);
    for (std::size_t f = 0; f < nf; ++f)
        s.face_component[f] = s.vertex_component[m.triangles[f][0]];
    return s;
}

// Boundary loops: directed edges without their twin, chained head to tail. Works on any soup
// (a non-manifold vertex just continues with one of its outgoing boundary edges).
std::vector<std::vector<std::uint32_t>> boundary_loops(const MeshArrays& m) {
    auto key = [](std::uint32_t a, std::uint32_t b) {
        return (static_cast<std::uint64_t>(a) << 32) | b;
    };
    std::unordered_map<std::uint64_t, int> directed;
    directed.reserve(m.num_triangles() * 3);
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) ++directed[key(t[static_cast<std::size_t>(k)], t[(k + 1) % 3])];
    std::unordered_multimap<std::uint32_t, std::uint32_t> next;  // boundary edge a -> b
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t[static_cast<std::size_t>(k)], b = t[(k + 1) % 3];
            if (!directed.count(key(b, a))) next.emplace(a, b);
        }
    std::vector<std::vector<std::uint32_t>> loops;
    while (!next.empty()) {
        auto it = next.begin();
        const std::uint32_t start = it->first;
        std::vector<std::uint32_t> loop{start};
        std::uint32_t cur = it->second;
        next.erase(it);
        while (cur != start) {
            loop.push_back(cur);
            auto nx = next.find(cur);
            if (nx == next.end()) break;  // an open chain (inconsistent orientation): keep it
            cur = nx->second;
            next.erase(nx);
        }
        if (loop.size() >= 3) loops.push_back(std::move(loop));
    }
    return loops;
}

// ---- [SECTION] open base
// -------------------------------------------------------------------------

struct OpenBaseFit {
    bool found = false;
    Vec3 point = Vec3::Zero();
    Vec3 direction = Vec3::UnitZ();  // signed: towards the side the surface lies on
    double area_fraction = 0.0;      // |vector area of the loop| / component area
    double one_sided = 0.0;          // 0..1: how much of the surface lies on one side
};

struct Component {
    std::vector<std::uint32_t> vertices;
    std::vector<std::uint32_t> faces;
    double area = 0.0;
    double diagonal = 0.0;
    OpenBaseFit base;
};

// Weighted least-squares plane through points: (centroid, unit normal, eigenvalues ascending).
struct PlaneFit {
    Vec3 point = Vec3::Zero(), normal = Vec3::UnitZ(), eigenvalues = Vec3::Zero();
};
PlaneFit fit_plane(const std::vector<Vec3>& pts, const std::vector<double>& w) {
    PlaneFit p;
    double ws = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        p.point += w[i] * pts[i];
        ws += w[i];
    }
    if (!(ws > 0.0)) return p;
    p.point /= ws;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < pts.size(); ++i)
        C.noalias() += w[i] * (pts[i] - p.point) * (pts[i] - p.point).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C / ws);
    p.normal = es.eigenvectors().col(0).normalized();
    p.eigenvalues = es.eigenvalues();
    return p;
}

// Which side of the plane (point, n) the component's faces lie on, ignoring a band of +-band:
// returns the area-weighted mean sign (in [-1, 1]; 0 when nothing lies outside the band).
double side_of(const Surface& s, const Component& c, const Vec3& point, const Vec3& n,
               double band) {
    double signed_area = 0.0, outside = 0.0;
    for (auto f : c.faces) {
        const double h = (s.face_centroid[f] - point).dot(n);
        if (std::abs(h) <= band) continue;
        signed_area += h > 0 ? s.face_area[f] : -s.face_area[f];
        outside += s.face_area[f];
    }
    return outside > 0.0 ? signed_area / outside : 0.0;
}

// The component's boundary loop with the largest vector area (the normal of its best-fit plane
// times its area, independent of the loop's wiggles), signed towards the side the surface lies
// on. Holes of a few triangles do not count (< 3 % of the component's area).
void find_open_base(const Surface& s, const std::vector<std::vector<std::uint32_t>>& loops,
                    Component& c) {
    const auto& P = s.mesh->positions;
    const int id = s.vertex_component[c.vertices.front()];
    OpenBaseFit& b = c.base;
    double best = 0.0;
    for (const auto& loop : loops) {
        if (s.vertex_component[loop.front()] != id) continue;
        // Centre of the loop as a curve (edge midpoints weighted by length: uneven sampling of
        // the rim does not pull it).
        Vec3 centre = Vec3::Zero();
        double length = 0.0;
        for (std::size_t i = 0; i < loop.size(); ++i) {
            const Vec3 &p = P[loop[i]], &q = P[loop[(i + 1) % loop.size()]];
            centre += (q - p).norm() * 0.5 * (p + q);
            length += (q - p).norm();
        }
        if (!(length > 0.0)) continue;
        centre /= length;
        Vec3 vector_area = Vec3::Zero();
        for (std::size_t i = 0; i < loop.size(); ++i)
            vector_area +=
                0.5 * (P[loop[i]] - centre).cross(P[loop[(i + 1) % loop.size()]] - centre);
        if (vector_area.norm() > best) {
            best = vector_area.norm();
            b.point = centre;
            b.direction = vector_area / best;
        }
    }
    if (!(best > 0.03 * c.area)) return;
    b.found = true;
    b.area_fraction = best / c.area;
    const double side = side_of(s, c, b.point, b.direction, 0.02 * c.diagonal);
    if (side < 0.0) b.direction = -b.direction;
    b.one_sided = std::abs(side);
}

// ---- [SECTION] cusp-tip plane -------------------------------------------------------------------

// The cusp tips of the components, seen from `d` (find_cusp_tips, one group per component).
std::vector<Vec3> cusp_tips(const Surface& s, const std::vector<const Component*>& comps,
                            const Vec3& d, const OcclusalOptions& opt) {
    std::vector<std::vector<std::uint32_t>> groups;
    for (const Component* c : comps) groups.push_back(c->vertices);
    CuspTipOptions tip_options;
    tip_options.radius_mm = opt.cusp_radius_mm;
    return find_cusp_tips(s.mesh->positions, groups, d, tip_options);
}

// The plane through the tips, one round of outlier rejection; false when fewer than 3 tips or
// they lie along a line (the incisal edge of a front tooth).
bool tip_plane(std::vector<Vec3>& tips, const Vec3& d, Vec3* normal) {
    for (int round = 0; round < 2; ++round) {
        if (tips.size() < 3) return false;
        const PlaneFit f = fit_plane(tips, std::vector<double>(tips.size(), 1.0));
        const double s1 = std::sqrt(std::max(f.eigenvalues[2], 0.0));
        const double s2 = std::sqrt(std::max(f.eigenvalues[1], 0.0));
        if (!(s1 > 0.0) || s2 / s1 < 0.15) return false;
        *normal = f.normal.dot(d) < 0.0 ? Vec3(-f.normal) : f.normal;
        if (round == 1) break;
        std::vector<double> r;
        for (const auto& t : tips) r.push_back(std::abs((t - f.point).dot(f.normal)));
        std::vector<double> sorted = r;
        std::nth_element(sorted.begin(),
                         sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                         sorted.end());
        const double limit = std::max(2.5 * sorted[sorted.size() / 2], 0.05);
        std::vector<Vec3> kept;
        for (std::size_t i = 0; i < tips.size(); ++i)
            if (r[i] <= limit) kept.push_back(tips[i]);
        if (kept.size() == tips.size()) break;
        tips = std::move(kept);
    }
    return true;
}

// How much the local height maxima seen from `d` stand out: over the tips, the sum of (tip height
// - mean height of the vertices within the cusp radius). Large on the chewing side (cusps,
// incisal ridges), small on a smooth cervical cap or a flat model base.
double cusp_relief(const Surface& s, const std::vector<const Component*>& comps, const KdTree& tree,
                   const Vec3& d, const OcclusalOptions& opt, std::size_t* tip_count) {
    const auto& P = tree.points();
    const std::vector<Vec3> tips = cusp_tips(s, comps, d, opt);
    double relief = 0.0;
    double diagonal = 0.0;
    for (const Component* c : comps) diagonal = std::max(diagonal, c->diagonal);
    const double R = std::min(opt.cusp_radius_mm, 0.15 * diagonal);
    for (const Vec3& t : tips) {
        const auto near = tree.within_radius(t, R);
        if (near.empty()) continue;
        double mean = 0.0;
        for (const auto& n : near) mean += P[n.index].dot(d);
        relief += t.dot(d) - mean / static_cast<double>(near.size());
    }
    *tip_count = tips.size();
    return relief;
}

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
    char buf[200];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}

}  // namespace

// ---- [SECTION] estimate_occlusal_direction ------------------------------------------------------

Result<OcclusalDirection> estimate_occlusal_direction(const TriMesh& scan,
                                                      const OcclusalOptions& options) {
    return estimate_occlusal_direction(to_arrays(scan), options);
}

Result<OcclusalDirection> estimate_occlusal_direction(const MeshArrays& m,
                                                      const OcclusalOptions& opt) {
    if (m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput,
                          "occlusal direction: the mesh has no faces; load a scan first");
    for (std::size_t i = 0; i < m.num_vertices(); ++i)
        if (!m.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "occlusal direction: vertex " + std::to_string(i) + " is not finite");
    for (std::size_t f = 0; f < m.num_triangles(); ++f)
        for (auto v : m.triangles[f])
            if (v >= m.num_vertices())
                return make_error(ErrorCode::InvalidInput,
                                  "occlusal direction: face " + std::to_string(f) +
                                      " refers to vertex " + std::to_string(v) + " of " +
                                      std::to_string(m.num_vertices()));
    if (!(opt.cusp_radius_mm > 0.0) || !(opt.max_refinement_rad >= 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "occlusal direction: options out of range (need cusp_radius_mm > 0, "
                          "max_refinement_rad >= 0)");
    const Surface s = make_surface(m);
    if (!(s.area > 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "occlusal direction: every face is degenerate (zero area)");

    // Components, with their own size; crumbs (< 2 % of the area) are left out.
    std::vector<Component> comps(static_cast<std::size_t>(s.components));
    for (std::size_t v = 0; v < m.num_vertices(); ++v)
        if (s.vertex_component[v] >= 0)
            comps[static_cast<std::size_t>(s.vertex_component[v])].vertices.push_back(
                static_cast<std::uint32_t>(v));
    for (std::size_t f = 0; f < m.num_triangles(); ++f) {
        auto& c = comps[static_cast<std::size_t>(s.face_component[f])];
        c.faces.push_back(static_cast<std::uint32_t>(f));
        c.area += s.face_area[f];
    }
    const auto loops = boundary_loops(m);
    std::vector<const Component*> used;
    const Component* largest = nullptr;
    for (Component& c : comps) {
        if (!(c.area > 0.02 * s.area)) continue;
        BoundingBox box;
        for (auto v : c.vertices) box.extend(m.positions[v]);
        c.diagonal = box.size().norm();
        find_open_base(s, loops, c);
        used.push_back(&c);
        if (!largest || c.area > largest->area) largest = &c;
    }

    OcclusalDirection out;
    std::vector<const Component*> refine_on;
    if (largest->base.found) {
        const OpenBaseFit& b = largest->base;
        out.cue = OcclusalCue::OpenBase;
        out.base_direction = b.direction;
        out.base_point = b.point;
        // A large opening (>= 15 % of the area, a scan's rim is ~45 %) and the surface all on one
        // side of it; a flat sheet lies in its rim's plane and gets 0.
        out.confidence = std::min(1.0, b.area_fraction / 0.15) * b.one_sided;
        out.components = 1;
        refine_on.push_back(largest);
        out.summary =
            fmt("open base: the largest boundary loop spans %.0f %% of the surface's "
                "area, %.0f %% of the surface on one side of it",
                100.0 * b.area_fraction, 100.0 * b.one_sided);
    } else {
        // Closed pieces: the flattest principal axis of all of them, signed by the cusp relief.
        Vec3 centre = Vec3::Zero();
        double area = 0.0;
        for (const Component* c : used)
            for (auto f : c->faces) {
                centre += s.face_area[f] * s.face_centroid[f];
                area += s.face_area[f];
            }
        centre /= area;
        Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
        for (const Component* c : used)
            for (auto f : c->faces)
                C.noalias() += s.face_area[f] * (s.face_centroid[f] - centre) *
                               (s.face_centroid[f] - centre).transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(C / area);
        const Vec3 lambda = pca.eigenvalues().cwiseMax(0.0);
        const double ratio = lambda[1] > 0.0 ? lambda[0] / lambda[1] : 1.0;
        const Vec3 e0 = pca.eigenvectors().col(0).normalized();
        const bool arch = used.size() >= 2 && ratio < 0.15;
        // A molar crown's ratio is ~0.3, an arch's ~0.03; a front tooth's crown ~0.85, a sphere 1.
        const double axis_strength = arch ? std::clamp((0.15 - ratio) / 0.075, 0.0, 1.0)
                                          : std::clamp((0.6 - ratio) / 0.3, 0.0, 1.0);
        std::vector<Vec3> all_points;
        for (const Component* c : used)
            for (auto v : c->vertices) all_points.push_back(m.positions[v]);
        const KdTree tree(std::move(all_points));
        std::size_t tips_up = 0, tips_down = 0;
        const double up = cusp_relief(s, used, tree, e0, opt, &tips_up);
        const double down = cusp_relief(s, used, tree, -e0, opt, &tips_down);
        double contrast = up + down > 0.0 ? std::abs(up - down) / (up + down) : 0.0;
        bool occlusal_along_e0 = up >= down;
        std::size_t voters = 0;
        if (arch) {
            // Each back tooth (3 or more tips on one side) votes for its side with the difference
            // of its reliefs; front teeth have no cusps and their ridges and cervical closures
            // vote either way. The contrast is then how far the votes agree.
            double sum = 0.0, sum_abs = 0.0;
            for (const Component* c : used) {
                std::size_t n_up = 0, n_down = 0;
                const double u = cusp_relief(s, {c}, tree, e0, opt, &n_up);
                const double dn = cusp_relief(s, {c}, tree, -e0, opt, &n_down);
                if (std::max(n_up, n_down) < 3) continue;
                sum += u - dn;
                sum_abs += std::abs(u - dn);
                ++voters;
            }
            if (voters > 0 && sum_abs > 0.0) {
                contrast = std::abs(sum) / sum_abs;
                occlusal_along_e0 = sum >= 0.0;
            }
        }
        // A contrast of 0.4 (a molar crown: ~1.8 mm of relief on the cusps, ~0.5 mm on the cap)
        // or more is a clear side; fewer than 3 tips on the chosen side halves it.
        double side_strength = std::clamp(contrast / 0.4, 0.0, 1.0);
        if (arch ? voters < 2 : (occlusal_along_e0 ? tips_up : tips_down) < 3) side_strength *= 0.5;
        out.cue = arch ? OcclusalCue::ArchPlane : OcclusalCue::CuspSide;
        out.base_direction = occlusal_along_e0 ? e0 : Vec3(-e0);
        out.base_point = centre;
        out.confidence = axis_strength * side_strength;
        out.components = used.size();
        refine_on = used;
        if (!(axis_strength > 0.0) || !(side_strength > 0.0))
            return make_error(
                ErrorCode::NotFound,
                "occlusal direction: no cue on this surface: it is closed and " +
                    std::string(!(axis_strength > 0.0)
                                    ? fmt("not flat along any axis (extent ratio %.2f)", ratio)
                                    : "shows no more cusp relief on one side than on the other") +
                    "; set the occlusal direction by hand");
        const double relief_occlusal = occlusal_along_e0 ? up : down;
        const double relief_other = occlusal_along_e0 ? down : up;
        if (arch)
            out.summary =
                std::to_string(used.size()) + " teeth in a flat layout" +
                fmt(" (extent ratio %.3f); %.0f back teeth", ratio, static_cast<double>(voters)) +
                fmt(" agree to %.0f %% on the side of the cusps", 100.0 * contrast);
        else
            out.summary = "one closed piece" +
                          fmt(" (extent ratio %.3f); cusp relief %.2f mm on the occlusal side",
                              ratio, relief_occlusal) +
                          fmt(" against %.2f mm on the other (%.0f tips)", relief_other,
                              static_cast<double>(occlusal_along_e0 ? tips_up : tips_down));
    }
    out.direction = out.base_direction;

    const bool refine =
        opt.refinement == CuspRefinement::Always ||
        (opt.refinement == CuspRefinement::ClosedOnly && out.cue != OcclusalCue::OpenBase);
    if (refine && out.confidence > 0.0) {
        Vec3 d = out.direction;
        std::vector<Vec3> tips;
        bool ok = false;
        for (int round = 0; round < 2; ++round) {
            std::vector<Vec3> found = cusp_tips(s, refine_on, d, opt);
            Vec3 n;
            if (!tip_plane(found, d, &n)) break;
            if (std::acos(std::clamp(n.dot(out.base_direction), -1.0, 1.0)) >
                opt.max_refinement_rad)
                break;
            d = n;
            tips = std::move(found);
            ok = true;
        }
        if (ok) {
            out.direction = d;
            out.refined = true;
            out.cusp_tips = std::move(tips);
            out.refinement_rad =
                std::acos(std::clamp(out.direction.dot(out.base_direction), -1.0, 1.0));
            out.summary += "; refined by the plane of " + std::to_string(out.cusp_tips.size()) +
                           " cusp tips" +
                           fmt(" (%.1f deg from the base axis)", out.refinement_rad * 180.0 / M_PI);
        }
    }
    out.summary += fmt("; confidence %.2f", out.confidence);
    if (out.confidence < kLowOcclusalConfidence)
        out.summary += " (low: confirm or flip the occlusal direction)";
    return out;
}

}  // namespace crownprep::geo
