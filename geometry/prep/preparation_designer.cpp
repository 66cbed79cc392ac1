#include "geometry/prep/preparation_designer.h"

// [SECTION] helpers: formatting, places, mesh checks
// [SECTION] section profile: the rows of one wall generator
// [SECTION] Impl: create()
// [SECTION] design(): generators and the Δl search
// [SECTION] design(): cap, bands and assembly
// [SECTION] design(): validity checks, pulp, figures

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <list>
#include <map>
#include <unordered_map>

#include "geometry/prep/detail/axis_frame.h"
#include "geometry/prep/detail/margin_outline.h"
#include "geometry/prep/detail/occlusal_cap.h"
#include "geometry/prep/detail/occlusal_field.h"
#include "geometry/prep/detail/pulp_distance.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

using prep_detail::AxisFrame;
using prep_detail::MarginOutline;
using prep_detail::OcclusalField;

const char* to_string(PrepRegion region) {
    switch (region) {
        case PrepRegion::Root:
            return "root";
        case PrepRegion::Shoulder:
            return "shoulder";
        case PrepRegion::Axial:
            return "axial";
        case PrepRegion::Occlusal:
            return "occlusal";
    }
    return "root";
}

namespace {

// ---------------------------------------------------------------------------------------------
// [SECTION] helpers: formatting, places, mesh checks
// ---------------------------------------------------------------------------------------------

constexpr double kPi = 3.14159265358979323846;
constexpr double kArcSagittaMm = 0.002;  ///< chord error allowed on the rounding arcs
/// Generators are added between two neighbours until the occlusal boundary midway lies this close
/// to the chord between theirs (mm), so the wall's top edge follows the ideal ruled surface.
constexpr double kDensifyToleranceMm = 1e-3;
constexpr int kDensifyDepth = 4;
constexpr double kMinStraightWallMm = 0.05;
/// Margin points closer than this (mm) to the previous one are dropped before the cut.
constexpr double kMarginMinSpacingMm = 0.02;
/// Rows of the wall are made strictly star-shaped with this least polar-angle step (rad) ...
constexpr double kMinAngleStepRad = 2e-6;
/// ... moving points along the outline by at most this (mm); more means a real fold.
constexpr double kMaxTangentialMoveMm = 0.05;
/// Corners closer than this in the plane (mm) form one stack (see design()).
constexpr double kStackMm = 0.005;

std::string fmt(double v, const char* f = "%.2f") {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

double signed_volume(const MeshArrays& m) {
    double v = 0.0;
    for (const auto& t : m.triangles)
        v += m.positions[t[0]].dot(m.positions[t[1]].cross(m.positions[t[2]]));
    return v / 6.0;
}

/// Counts edges with one face (open) and with more than two (non-manifold).
void edge_counts(const MeshArrays& m, std::size_t& open, std::size_t& nonmanifold) {
    std::unordered_map<std::uint64_t, int> count;
    count.reserve(m.triangles.size() * 3);
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = t[static_cast<std::size_t>(k)],
                          b = t[static_cast<std::size_t>((k + 1) % 3)];
            if (a > b) std::swap(a, b);
            ++count[(static_cast<std::uint64_t>(a) << 32) | b];
        }
    open = nonmanifold = 0;
    for (const auto& [k, c] : count) {
        if (c == 1) ++open;
        if (c > 2) ++nonmanifold;
    }
}

// ---------------------------------------------------------------------------------------------
// [SECTION] section profile: the rows of one wall generator
// ---------------------------------------------------------------------------------------------
// Section coordinates of a generator: s = horizontal distance inward from the virtual corner C
// (along -n), h = height above C. The margin point is at (-w, 0); the wall line is
// λ·(sin β, cos β), β = half the convergence.

struct ShoulderShape {
    double d1 = 0.0;    ///< tangent distance of the internal rounding from C (0 = sharp)
    double rho1 = 0.0;  ///< its radius
    int segments = 0;   ///< arc segments
    /// Section points strictly between the margin and the wall bottom B (original generators only).
    std::vector<Eigen::Vector2d> rows;
    Eigen::Vector2d bottom = Eigen::Vector2d::Zero();  ///< B: where the straight wall starts
};

int arc_segments(double radius, double turn_rad) {
    if (!(radius > 0) || !(turn_rad > 0)) return 1;
    const double step = 2.0 * std::acos(std::max(0.0, 1.0 - kArcSagittaMm / radius));
    return std::clamp(static_cast<int>(std::ceil(turn_rad / std::max(step, 1e-3))), 2, 32);
}

ShoulderShape shoulder_shape(const PreparationParams& p) {
    ShoulderShape s;
    const double beta = 0.5 * p.convergence_rad;
    const double w = p.shoulder_width_mm;
    const double k = std::tan(0.25 * kPi - 0.5 * beta);  // d1 = rho1 * k
    if (p.margin_type == MarginType::RoundedShoulder && p.shoulder_radius_mm * k > 1e-3) {
        s.rho1 = p.shoulder_radius_mm;
        s.d1 = std::min(s.rho1 * k, w);
    } else if (p.margin_type == MarginType::Chamfer) {
        s.d1 = w;
        s.rho1 = w / k;
    }
    if (s.d1 <= 0.0) return s;  // sharp: B = C
    const Eigen::Vector2d centre(-s.d1, s.rho1);
    s.segments = arc_segments(s.rho1, 0.5 * kPi - beta);
    // T1 (on the ledge) unless it is the margin itself (chamfer), then the arc, then T2 = B.
    if (s.d1 < w - 1e-9) s.rows.push_back({-s.d1, 0.0});
    for (int i = 1; i < s.segments; ++i) {
        const double a = -0.5 * kPi + (0.5 * kPi - beta) * i / s.segments;
        s.rows.push_back(centre + s.rho1 * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    s.bottom = s.d1 * Eigen::Vector2d(std::sin(beta), std::cos(beta));
    return s;
}

/// One axial-wall generator: a vertical section through a margin point (or between two).
struct Generator {
    double param = 0.0;                                ///< margin index + fraction
    bool original = false;                             ///< at a margin point: has the shoulder rows
    Eigen::Vector3d corner = Eigen::Vector3d::Zero();  ///< C, axis frame
    Eigen::Vector2d n = Eigen::Vector2d::UnitX();      ///< outward outline normal
    double lambda_top = 0.0;                           ///< A' = C + λ·(sin β, cos β)
    double dl = 0.0;                                   ///< the Δl found (horizontal, mm)
    Eigen::Vector2d cap_slope_dir = Eigen::Vector2d::Zero();
    double cap_gradient = 0.0;  ///< d(height)/ds of the reduced surface at A', inward
    OcclusalField::Hit hit;     ///< the cap triangle under O
    Eigen::Vector3d o = Eigen::Vector3d::Zero();  ///< O: the cap's boundary point (axis frame)
    /// Rows from B (wall bottom) up to, not including, O (axis frame).
    std::vector<Eigen::Vector3d> rows;
    double wall_bottom_z = 0.0, wall_top_z = 0.0;

    Eigen::Vector3d at(const Eigen::Vector2d& sh) const {
        return corner + Eigen::Vector3d(-n.x() * sh.x(), -n.y() * sh.x(), sh.y());
    }
};

// ---------------------------------------------------------------------------------------------
// [SECTION] Impl: create()
// ---------------------------------------------------------------------------------------------

struct OutlineCache {
    std::shared_ptr<const MarginOutline> outline;
    std::vector<float> root_pulp_mm;  ///< per root vertex (when a pulp is given)
    double root_volume6 = 0.0;        ///< 6 × the root part's signed-volume contribution
};

}  // namespace

struct PreparationDesigner::Impl {
    AxisFrame frame;
    Axis axis;
    TriMesh tooth;
    MeshArrays tooth_arrays;
    std::vector<Eigen::Vector3d> tooth_local;
    TriangleBvh tooth_bvh;
    std::vector<Eigen::Vector3d> margin;
    OcclusalField field;
    std::optional<prep_detail::PulpDistance> pulp;
    bool have_directions = false;
    Eigen::Vector2d mesial = Eigen::Vector2d::UnitX(), lingual = Eigen::Vector2d::UnitY();
    double top_z = 0.0;
    double original_volume = 0.0;
    std::size_t root_triangles_at_zero = 0;
    // Caches: outlines by margin height (the last few), the last smoothing.
    std::list<std::pair<double, OutlineCache>> outlines;
    double smoothing_sigma = -1.0;
    std::vector<double> smoothing;

    std::string place(const Eigen::Vector3d& local) const {
        const Eigen::Vector2d d = local.head<2>().norm() > 1e-9
                                      ? Eigen::Vector2d(local.head<2>().normalized())
                                      : Eigen::Vector2d::UnitX();
        return prep_detail::describe_azimuth(d, have_directions ? &mesial : nullptr,
                                             have_directions ? &lingual : nullptr);
    }

    Result<const OutlineCache*> outline_for(double margin_height) {
        for (auto it = outlines.begin(); it != outlines.end(); ++it)
            if (std::abs(it->first - margin_height) < 1e-9) {
                outlines.splice(outlines.begin(), outlines, it);  // most recent first
                return &outlines.front().second;
            }
        std::vector<Eigen::Vector3d> loop = margin;
        if (std::abs(margin_height) >= 1e-9) {
            auto moved = prep_detail::shift_margin(tooth_bvh, frame, margin, margin_height);
            if (!moved) return moved.error();
            loop = std::move(*moved);
        }
        // No crowded points for the cut: a level set's edge crossings are µm apart in places, and
        // after a move along the axis such neighbours can swap order; the root's boundary would
        // then zigzag along the axis and the ledge fold there.
        loop = prep_detail::thin_loop(loop, kMarginMinSpacingMm);
        auto outline = prep_detail::make_margin_outline(tooth, loop, frame, top_z, 0.5);
        if (!outline) {
            Error e = outline.error();
            if (std::abs(margin_height) >= 1e-9)
                e.message +=
                    " (with the margin moved " + fmt(margin_height) + " mm along the axis)";
            return e;
        }
        OutlineCache c;
        c.outline = std::make_shared<const MarginOutline>(std::move(*outline));
        const MeshArrays& root = c.outline->root;
        for (const auto& t : root.triangles)
            c.root_volume6 +=
                root.positions[t[0]].dot(root.positions[t[1]].cross(root.positions[t[2]]));
        if (pulp) {
            c.root_pulp_mm.resize(root.positions.size());
            for (std::size_t v = 0; v < root.positions.size(); ++v)
                c.root_pulp_mm[v] = static_cast<float>(std::clamp(
                    pulp->approx(frame.to_local(root.positions[v])), 0.0, pulp->reach()));
        }
        outlines.emplace_front(margin_height, std::move(c));
        // Keep margin height 0 and the three most recent others.
        while (outlines.size() > 4) {
            auto victim = std::prev(outlines.end());
            if (std::abs(victim->first) < 1e-9) victim = std::prev(victim);
            outlines.erase(victim);
        }
        return &outlines.front().second;
    }

    const std::vector<double>& smoothing_for(double sigma) {
        if (sigma != smoothing_sigma) {
            smoothing = field.smoothing_offsets(sigma);
            smoothing_sigma = sigma;
        }
        return smoothing;
    }

    Result<PreparationDesign> design(const PreparationParams& params);
    Result<PreparationDesign> assemble(const PreparationParams& params, const OutlineCache& cache,
                                       const ShoulderShape& shoulder, std::vector<Generator>& gens,
                                       std::size_t inserted, const std::vector<double>& zr,
                                       const std::vector<double>& delta);
};

PreparationDesigner::PreparationDesigner() = default;
PreparationDesigner::PreparationDesigner(PreparationDesigner&&) noexcept = default;
PreparationDesigner& PreparationDesigner::operator=(PreparationDesigner&&) noexcept = default;
PreparationDesigner::~PreparationDesigner() = default;

const Axis& PreparationDesigner::axis() const {
    return impl_->axis;
}
std::size_t PreparationDesigner::tooth_triangles() const {
    return impl_->tooth_arrays.triangles.size();
}
std::size_t PreparationDesigner::root_triangles() const {
    return impl_->root_triangles_at_zero;
}

Result<PreparationDesigner> PreparationDesigner::create(const PreparationInput& input,
                                                        const Progress& progress) {
    auto cancelled = [] {
        return make_error(ErrorCode::Cancelled, "preparation design cancelled");
    };
    if (!input.tooth || input.tooth->n_faces() == 0)
        return make_error(ErrorCode::InvalidInput, "preparation: no tooth mesh (or an empty one)");
    if (input.margin.size() < 3)
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the margin has " + std::to_string(input.margin.size()) +
                              " points; a closed loop needs at least 3 (trace the margin first)");
    for (std::size_t i = 0; i < input.margin.size(); ++i)
        if (!input.margin[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "preparation: margin point " + std::to_string(i) + " is not finite");
    if (!input.axis.origin.allFinite() || !input.axis.direction.allFinite() ||
        !(input.axis.direction.norm() > 1e-9))
        return make_error(ErrorCode::InvalidInput,
                          "preparation: the axis needs a finite origin and a non-zero direction");

    {
        // The axis must be the tooth's long axis: roughly along the normal of the margin loop
        // (its vector area, Σ ½ (p_i - c) × (p_i+1 - c)).
        Eigen::Vector3d c = Eigen::Vector3d::Zero(), area = Eigen::Vector3d::Zero();
        for (const auto& m : input.margin) c += m;
        c /= static_cast<double>(input.margin.size());
        for (std::size_t i = 0; i < input.margin.size(); ++i)
            area +=
                0.5 * (input.margin[i] - c).cross(input.margin[(i + 1) % input.margin.size()] - c);
        const double cosang =
            area.norm() > 0 ? std::abs(area.normalized().dot(input.axis.direction.normalized()))
                            : 0.0;
        if (cosang < std::cos(45.0 * kPi / 180.0))
            return make_error(
                ErrorCode::InvalidInput,
                "preparation: the axis is " + fmt(std::acos(cosang) * 180.0 / kPi, "%.0f") +
                    "° away from the normal of the margin loop (at most 45°); it must be "
                    "the tooth's long axis, pointing occlusally");
    }
    PreparationDesigner d;
    d.impl_ = std::unique_ptr<Impl>(new Impl());
    Impl& im = *d.impl_;
    im.axis.origin = input.axis.origin;
    im.axis.direction = input.axis.direction.normalized();
    im.frame = AxisFrame::make(im.axis.origin, im.axis.direction, input.mesial_direction);
    if (input.mesial_direction && input.lingual_direction) {
        const Eigen::Vector2d m = im.frame.R.transpose().col(0).head<2>();
        (void)m;
        Eigen::Vector3d ml = im.frame.R.transpose() * *input.mesial_direction;
        Eigen::Vector3d ll = im.frame.R.transpose() * *input.lingual_direction;
        if (ml.head<2>().norm() > 1e-6 && ll.head<2>().norm() > 1e-6) {
            im.mesial = ml.head<2>().normalized();
            im.lingual = ll.head<2>().normalized();
            im.have_directions = true;
        }
    }

    // The tooth: finite, closed, manifold, outward.
    im.tooth = *input.tooth;
    im.tooth_arrays = to_arrays(im.tooth);
    for (std::size_t v = 0; v < im.tooth_arrays.positions.size(); ++v)
        if (!im.tooth_arrays.positions[v].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "preparation: tooth vertex " + std::to_string(v) + " is not finite");
    {
        std::size_t open = 0, nonmanifold = 0;
        edge_counts(im.tooth_arrays, open, nonmanifold);
        if (open || nonmanifold)
            return make_error(ErrorCode::InvalidInput,
                              "preparation: the tooth mesh must be closed and manifold (" +
                                  std::to_string(open) + " open edges, " +
                                  std::to_string(nonmanifold) +
                                  " non-manifold edges); fill the holes first");
    }
    im.original_volume = signed_volume(im.tooth_arrays);
    if (!(im.original_volume > 0.0))
        return make_error(
            ErrorCode::InvalidInput,
            "preparation: the tooth mesh is inside out (negative volume); flip its faces");
    im.tooth_local.resize(im.tooth_arrays.positions.size());
    im.top_z = -1e300;
    for (std::size_t v = 0; v < im.tooth_local.size(); ++v) {
        im.tooth_local[v] = im.frame.to_local(im.tooth_arrays.positions[v]);
        im.top_z = std::max(im.top_z, im.tooth_local[v].z());
    }
    progress.report(0.05, "tooth BVH");
    im.tooth_bvh = TriangleBvh(im.tooth_arrays);
    if (progress.cancelled()) return cancelled();

    // The margin must lie on the surface (the cut checks too; this names the point).
    for (std::size_t i = 0; i < input.margin.size(); ++i) {
        const auto cp = im.tooth_bvh.closest_point(input.margin[i]);
        if (!cp || cp->distance > 0.5)
            return make_error(ErrorCode::InvalidInput,
                              "preparation: margin point " + std::to_string(i) + " lies " +
                                  fmt(cp ? cp->distance : 0.0) +
                                  " mm off the tooth surface (at most 0.5 mm); is the margin from "
                                  "this tooth, in the same frame?");
    }
    im.margin = input.margin;

    progress.report(0.1, "cut along the margin");
    {
        auto zero = im.outline_for(0.0);
        if (!zero) return zero.error();
        im.root_triangles_at_zero = (*zero)->outline->root.triangles.size();
    }
    if (progress.cancelled()) return cancelled();
    const MarginOutline& zero = *im.outlines.front().second.outline;

    progress.report(0.6, "occlusal height field");
    auto field = OcclusalField::build(im.tooth_local, im.tooth_arrays, zero.min_z - 1.5);
    if (!field) return field.error();
    im.field = std::move(*field);
    if (progress.cancelled()) return cancelled();

    if (input.pulp) {
        progress.report(0.8, "pulp distance");
        auto pd = prep_detail::PulpDistance::build(*input.pulp, im.frame, zero.min_z - 1.5);
        if (!pd) return pd.error();
        im.pulp = std::move(*pd);
        // The cached zero outline was made before the pulp: fill its root thickness now.
        auto& c = im.outlines.front().second;
        c.root_pulp_mm.resize(c.outline->root.positions.size());
        for (std::size_t v = 0; v < c.outline->root.positions.size(); ++v)
            c.root_pulp_mm[v] = static_cast<float>(
                std::clamp(im.pulp->approx(im.frame.to_local(c.outline->root.positions[v])), 0.0,
                           im.pulp->reach()));
    }
    progress.report(1.0, "done");
    return d;
}

Result<PreparationDesign> PreparationDesigner::design(const PreparationParams& params) {
    return impl_->design(params);
}

Result<PreparationDesign> design_preparation(const PreparationInput& input,
                                             const PreparationParams& params,
                                             const Progress& progress) {
    if (auto ok = params.validate(); !ok) return ok.error();
    auto designer = PreparationDesigner::create(input, progress);
    if (!designer) return designer.error();
    return designer->design(params);
}

// ---------------------------------------------------------------------------------------------
// [SECTION] design(): generators and the Δl search
// ---------------------------------------------------------------------------------------------

namespace {

struct TidyOutcome {
    bool ok = true;
    std::size_t error_index = 0;
    explicit operator bool() const { return ok; }
};

/// One row of the wall (axis frame, one point per generator) made into a simple star-shaped
/// loop: swallowtails collapse (prep_detail::remove_swallowtails), then µm back-steps move along
/// the tangents (prep_detail::make_star_shaped). Fails where the row still turns back by more
/// than kMaxTangentialMoveMm, naming the point.
TidyOutcome tidy_row(std::vector<Eigen::Vector3d>& pts,
                     const std::vector<Eigen::Vector2d>& tangents) {
    prep_detail::remove_swallowtails(pts);
    std::vector<Eigen::Vector2d> xy(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) xy[k] = pts[k].head<2>();
    std::size_t worst = 0;
    const double moved = prep_detail::make_star_shaped(xy, tangents, kMinAngleStepRad, &worst);
    TidyOutcome out;
    if (moved > kMaxTangentialMoveMm) {
        // Named where the sweep failed or had to move a point farthest (not where a winding
        // check of the half-moved row happens to start: that named the loop's first point).
        out.ok = false;
        out.error_index = worst;
        return out;
    }
    for (std::size_t k = 0; k < pts.size(); ++k) pts[k].head<2>() = xy[k];
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// [SECTION] design(): generators and the Δl search (continued)
// ---------------------------------------------------------------------------------------------

namespace {

/// The paper's Δl search (Fig 7) along one generator: the first Δl > 0 where the wall line from
/// the corner C, leaning by β, meets the reduced occlusal surface. g(Δl) = h(C + Δl·d) - (z_C +
/// Δl·cot β) is positive at 0 (the reduced surface above the shoulder) and the angle of CA' to
/// the axis equals β exactly where g = 0. Steps of g·tan β (where the wall reaches the current
/// surface height; capped at half an edge so no thin feature is jumped) bracket the first sign
/// change; false position (Illinois) then closes it to 1e-11 mm. `hint`: a top triangle near the
/// corner (a neighbour's answer) where the surface queries start walking.
struct SearchOutcome {
    enum Kind { Ok, NoSurfaceAtCorner, TooShort, SurfaceEnds } kind = Ok;
    double dl = 0.0;
    double g0 = 0.0;
    OcclusalField::Hit hit;
    Eigen::Vector2d xy = Eigen::Vector2d::Zero();
    double z = 0.0;
};

SearchOutcome delta_l_search(const OcclusalField& field, const std::vector<double>& zr,
                             const Eigen::Vector2d& c, double cz, const Eigen::Vector2d& inward,
                             double tan_beta, double min_height, std::uint32_t hint = 0xffffffffu) {
    SearchOutcome out;
    const double cot_beta = 1.0 / tan_beta;
    auto eval = [&](double l, double& g, OcclusalField::Hit& hit) {
        const auto h =
            hint == 0xffffffffu ? field.locate(c + l * inward) : field.locate(c + l * inward, hint);
        if (h) hint = h->triangle;
        if (!h) return false;
        hit = *h;
        g = field.height(*h, zr) - (cz + l * cot_beta);
        return true;
    };
    double l = 0.0, g = 0.0;
    OcclusalField::Hit hit;
    if (!eval(0.0, g, hit)) {
        out.kind = SearchOutcome::NoSurfaceAtCorner;
        return out;
    }
    out.g0 = g;
    if (g <= min_height) {
        out.kind = SearchOutcome::TooShort;
        return out;
    }
    const double cap = 0.5 * field.mean_edge_mm();
    double lo = l, glo = g, hi = -1.0, ghi = 0.0;
    OcclusalField::Hit hit_lo = hit, hit_hi = hit;
    for (int it = 0; it < 2000; ++it) {
        const double step = std::min(g * tan_beta, cap);
        if (step < 1e-13) break;  // converged from below (the surface rises inward)
        double g2;
        OcclusalField::Hit h2;
        if (!eval(l + step, g2, h2)) {
            out.kind = SearchOutcome::SurfaceEnds;
            return out;
        }
        if (g2 <= 0.0) {
            lo = l;
            glo = g;
            hit_lo = hit;
            hi = l + step;
            ghi = g2;
            hit_hi = h2;
            break;
        }
        l += step;
        g = g2;
        hit = h2;
    }
    if (hi < 0.0) {  // converged by the march itself
        out.dl = l;
        out.hit = hit;
    } else {
        int side = 0;
        double x = lo;
        OcclusalField::Hit hx = hit_lo;
        for (int it = 0; it < 100 && hi - lo > 1e-11; ++it) {
            x = (glo * hi - ghi * lo) / (glo - ghi);
            if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
            double gx;
            if (!eval(x, gx, hx)) {
                out.kind = SearchOutcome::SurfaceEnds;
                return out;
            }
            if (gx > 0.0) {
                lo = x;
                glo = gx;
                hit_lo = hx;
                if (side == +1) ghi *= 0.5;
                side = +1;
            } else {
                hi = x;
                ghi = gx;
                hit_hi = hx;
                if (side == -1) glo *= 0.5;
                side = -1;
            }
            if (gx == 0.0) break;
        }
        out.dl = x;
        out.hit = hx;
    }
    out.xy = c + out.dl * inward;
    out.z = field.height(out.hit, zr);
    return out;
}

}  // namespace

Result<PreparationDesign> PreparationDesigner::Impl::design(const PreparationParams& params) {
    if (auto ok = params.validate(); !ok) return ok.error();
    auto oc = outline_for(params.margin_height_mm);
    if (!oc) return oc.error();
    const OutlineCache& cache = **oc;
    const MarginOutline& outline = *cache.outline;
    const std::size_t nm = outline.loop.size();
    const double r = params.occlusal_reduction_mm;
    const double w = params.shoulder_width_mm;
    const double beta = 0.5 * params.convergence_rad;
    const double sb = std::sin(beta), cb = std::cos(beta), tb = std::tan(beta);
    const ShoulderShape shoulder = shoulder_shape(params);

    // Reduced (and smoothed) occlusal heights per top vertex, axis frame.
    const std::vector<double>& delta = smoothing_for(params.fissure_smoothing_mm);
    std::vector<double> zr(field.num_vertices());
    for (std::size_t v = 0; v < zr.size(); ++v) zr[v] = field.z()[v] - r + delta[v];

    auto where = [&](const Eigen::Vector3d& local) {
        return place(local) + " (" + fmt(local.z() - outline.min_z) +
               " mm above the lowest margin point)";
    };

    // Generators at the margin points.
    auto make_generator = [&](double param, const Eigen::Vector3d& corner, const Eigen::Vector2d& n,
                              bool original, Generator& g, const Generator* near) -> Result<void> {
        g.param = param;
        g.original = original;
        g.corner = corner;
        g.n = n;
        const SearchOutcome s =
            near ? delta_l_search(field, zr, corner.head<2>(), corner.z(), -n, tb, 0.0,
                                  near->hit.triangle)
                 : delta_l_search(field, zr, corner.head<2>(), corner.z(), -n, tb, 0.0);
        switch (s.kind) {
            case SearchOutcome::Ok:
                break;
            case SearchOutcome::NoSurfaceAtCorner:
            case SearchOutcome::SurfaceEnds:
                return make_error(ErrorCode::InvalidInput,
                                  "preparation: no occlusal surface seen from above over the "
                                  "shoulder " +
                                      where(corner) +
                                      "; the shoulder or the convergence reaches under an overhang "
                                      "(check the axis, or use a narrower shoulder)");
            case SearchOutcome::TooShort:
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the occlusal reduction of " + fmt(r) +
                        " mm brings the occlusal surface down to the shoulder " + where(corner) +
                        " (abutment too short: " + fmt(s.g0 + 0.0) +
                        " mm there); reduce the occlusal reduction or raise the margin");
        }
        g.dl = s.dl;
        g.lambda_top = s.dl / sb;
        g.hit = s.hit;
        g.cap_gradient = field.gradient(s.hit.triangle, zr).dot(-n);
        g.o = Eigen::Vector3d(s.xy.x(), s.xy.y(), s.z);
        return {};
    };

    std::vector<Generator> gens;
    gens.reserve(nm * 2);
    const std::vector<Eigen::Vector2d>& normals = outline.normal;
    std::vector<Eigen::Vector3d> corners(nm);
    for (std::size_t i = 0; i < nm; ++i) {
        const Eigen::Vector3d& m = outline.local[i];
        const Eigen::Vector2d& n = normals[i];
        corners[i] = Eigen::Vector3d(m.x() - w * n.x(), m.y() - w * n.y(), m.z());
    }
    // The inner shoulder line: at outline corners sharper than the shoulder width the offset
    // folds over (a swallowtail); its loop collapses onto the crossing, the true offset's corner,
    // so the ledge keeps its width along the sides and widens at the corner. Where the margin runs
    // steeply along the axis its projection can also step back by a few µm (the cut snaps to
    // mesh vertices); those corners move along the outline (not across it: the width stays
    // exact) until their polar angle increases.
    {
        std::vector<Eigen::Vector2d> tangents(nm);
        for (std::size_t i = 0; i < nm; ++i)
            tangents[i] = Eigen::Vector2d(-normals[i].y(), normals[i].x());
        if (auto ok = tidy_row(corners, tangents); !ok) {
            return make_error(
                ErrorCode::InvalidInput,
                "preparation: a " + fmt(w) + " mm shoulder is wider than the tooth allows " +
                    where(corners[ok.error_index]) +
                    ": the inner shoulder outline folds over there; use a narrower shoulder");
        }
    }
    // Where the margin runs (nearly) along the axis, consecutive corners stack up at one place
    // in the plane at different heights. The wall rising from a lower corner leans inward by
    // tan(β) per mm; if that corner is not at least that much inward of the one above, its wall
    // runs into the ledge above. Such a stack gets one generator, from its highest corner; the
    // ledge then fans from it down to the stack's margin points. (Where the margin runs down a
    // cervical constriction the lower corners lie well inward and keep their own generators.)
    std::vector<Eigen::Vector2d> gen_normals = normals;
    {
        auto stacked = [&](std::size_t top, std::size_t j) {
            const bool top_up = corners[top].z() >= corners[j].z();
            const Eigen::Vector3d& up = top_up ? corners[top] : corners[j];
            const Eigen::Vector3d& low = top_up ? corners[j] : corners[top];
            const Eigen::Vector2d& n_up = top_up ? normals[top] : normals[j];
            const Eigen::Vector2d d = low.head<2>() - up.head<2>();
            const Eigen::Vector2d t(-n_up.y(), n_up.x());
            return std::abs(d.dot(t)) < kStackMm && d.dot(n_up) > -0.5 * tb * (up.z() - low.z());
        };
        // Stacks are found walking the loop from a point that does not stack on its predecessor,
        // so a stack across the loop's first index stays one stack (the first index is wherever
        // the cut's boundary walk began).
        std::size_t first = 0;
        for (std::size_t k = 0; k < nm; ++k)
            if (!stacked((k + nm - 1) % nm, k)) {
                first = k;
                break;
            }
        std::size_t m = 0;  // points of the loop done, from `first`
        while (m < nm) {
            const std::size_t i = (first + m) % nm;
            std::size_t top = i, len = 1;
            while (m + len < nm && stacked(top, (i + len) % nm)) {
                const std::size_t j = (i + len) % nm;
                if (corners[j].z() > corners[top].z()) top = j;
                ++len;
            }
            if (len > 1)
                for (std::size_t q = 0; q < len; ++q) {
                    const std::size_t k = (i + q) % nm;
                    corners[k] = corners[top];
                    gen_normals[k] = normals[top];
                }
            m += len;
        }
    }
    // Originals first, then the inserted ones strip by strip (recursive midpoints).
    std::vector<Generator> originals(nm);
    for (std::size_t i = 0; i < nm; ++i)
        if (auto ok = make_generator(static_cast<double>(i), corners[i], gen_normals[i], true,
                                     originals[i], i > 0 ? &originals[i - 1] : nullptr);
            !ok)
            return ok.error();
    std::size_t inserted = 0;
    std::function<Result<void>(const Generator&, const Generator&, double, double, int)> refine;
    refine = [&](const Generator& a, const Generator& b, double ta, double tb_,
                 int depth) -> Result<void> {
        if (depth >= kDensifyDepth) return {};
        // Both ends on one triangle of the cap: the surface between them is flat, the chord exact.
        if (a.hit.triangle == b.hit.triangle) return {};
        const double tm = 0.5 * (ta + tb_);
        const std::size_t i = static_cast<std::size_t>(std::floor(a.param));
        const std::size_t j = (i + 1) % nm;
        const double t = tm;
        const Eigen::Vector3d corner = (1 - t) * corners[i] + t * corners[j];
        const Eigen::Vector2d n = ((1 - t) * gen_normals[i] + t * gen_normals[j]).normalized();
        Generator g;
        if (auto ok = make_generator(static_cast<double>(i) + t, corner, n, false, g,
                                     a.dl < b.dl ? &a : &b);
            !ok)
            return ok;
        if ((g.o - 0.5 * (a.o + b.o)).norm() <= kDensifyToleranceMm) return {};
        if (auto ok = refine(a, g, ta, tm, depth + 1); !ok) return ok;
        gens.push_back(g);
        ++inserted;
        return refine(g, b, tm, tb_, depth + 1);
    };
    for (std::size_t i = 0; i < nm; ++i) {
        gens.push_back(originals[i]);
        if (auto ok = refine(originals[i], originals[(i + 1) % nm], 0.0, 1.0, 0); !ok)
            return ok.error();
    }
    const std::size_t ng = gens.size();

    // Rows per generator: B, the straight wall, the line-angle rounding, then O on the cap.
    const Eigen::Vector2d u(sb, cb);
    const bool round_line_angle = params.line_angle_radius_mm > 1e-3;
    const double rho2 = params.line_angle_radius_mm;
    // The axio-occlusal rounding: in each generator's section, the circle of radius rho2 tangent
    // to the wall line and to the reduced occlusal surface. The cap is curved, so the circle is
    // found against the cap's tangent line at the contact point, which is iterated (start: the
    // tangent at A'; a few rounds converge to 1e-9 mm on a smooth cap).
    struct Fillet {
        Eigen::Vector2d centre = Eigen::Vector2d::Zero(), w = Eigen::Vector2d::Zero();
        Eigen::Vector2d t = Eigen::Vector2d::Zero();  ///< contact on the cap (section coords)
        OcclusalField::Hit hit;
        double a0 = 0.0, a1 = 0.0;
    };
    std::vector<Fillet> fillets(round_line_angle ? ng : 0);
    int k2 = 0;
    if (round_line_angle) {
        const Eigen::Vector2d nw(cb, -sb);  // into the prepared tooth from the wall
        double max_turn = 0.0;
        for (std::size_t k = 0; k < ng; ++k) {
            const Generator& g = gens[k];
            Fillet& f = fillets[k];
            Eigen::Vector2d P = g.lambda_top * u;  // A'
            double slope = g.cap_gradient;
            OcclusalField::Hit hit = g.hit;
            for (int it = 0; it < 8; ++it) {
                const Eigen::Vector2d v = Eigen::Vector2d(1.0, slope).normalized();
                const Eigen::Vector2d nl(v.y(), -v.x());  // into the tooth from the cap line
                Eigen::Matrix2d M;
                M << nw.x(), nw.y(), nl.x(), nl.y();
                const double det = M.determinant();
                if (!(std::abs(det) > 1e-9)) break;  // cap parallel to the wall: nothing to round
                f.centre = M.inverse() * Eigen::Vector2d(rho2, rho2 + P.dot(nl));
                f.w = f.centre - rho2 * nw;
                const Eigen::Vector2d t_line = f.centre - rho2 * nl;
                const Eigen::Vector3d tl = g.at(t_line);
                const auto h = field.locate(tl.head<2>());
                if (!h)
                    return make_error(ErrorCode::InvalidInput,
                                      "preparation: the line-angle rounding reaches past the "
                                      "occlusal surface " +
                                          where(tl) + "; use a smaller radius");
                hit = *h;
                const Eigen::Vector2d t_cap(t_line.x(), field.height(hit, zr) - g.corner.z());
                slope = field.gradient(hit.triangle, zr).dot(-g.n);
                const bool done = (t_cap - f.t).norm() < 1e-9;
                f.t = t_cap;
                P = t_cap;
                if (done) break;
            }
            f.hit = hit;
            f.a0 = std::atan2(f.w.y() - f.centre.y(), f.w.x() - f.centre.x());
            f.a1 = std::atan2(f.t.y() - f.centre.y(), f.t.x() - f.centre.x());
            max_turn = std::max(max_turn, std::abs(f.a0 - f.a1));
        }
        k2 = arc_segments(rho2, max_turn);
    }
    for (std::size_t k = 0; k < ng; ++k) {
        Generator& g = gens[k];
        const Eigen::Vector2d B = shoulder.bottom;
        const double lambda_b = shoulder.d1;  // B = C + d1·u (0 for a sharp shoulder)
        const double lambda_w = round_line_angle ? fillets[k].w.dot(u) : g.lambda_top;
        if (lambda_w - lambda_b < kMinStraightWallMm) {
            const Eigen::Vector3d at = g.at(B);
            if (round_line_angle || shoulder.d1 > 0)
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the roundings do not fit the axial wall " + where(at) +
                        " (the wall is " + fmt(g.lambda_top * cb, "%.3f") +
                        " mm tall there); use smaller radii or less occlusal reduction");
            if (g.lambda_top - lambda_b < 1e-6)
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the occlusal surface meets the shoulder " + where(at) +
                        " (abutment too short); reduce the occlusal reduction or raise "
                        "the margin");
        }
        g.rows.clear();
        g.rows.push_back(g.at(B));
        g.wall_bottom_z = g.rows.back().z();
        if (round_line_angle) {
            const Fillet& f = fillets[k];
            g.rows.push_back(g.at(f.w));
            g.wall_top_z = g.rows.back().z();
            for (int s = 1; s < k2; ++s) {
                const double a = f.a0 + (f.a1 - f.a0) * s / k2;
                g.rows.push_back(g.at(f.centre + rho2 * Eigen::Vector2d(std::cos(a), std::sin(a))));
            }
            g.hit = f.hit;
            g.o = g.at(f.t);  // on the cap
        } else {
            g.wall_top_z = g.o.z();
        }
    }
    // Every row of the wall without swallowtails and star-shaped about the axis (see the corners
    // above); the occlusal boundary points stay on the cap.
    {
        std::vector<Eigen::Vector2d> tangents(ng);
        for (std::size_t k = 0; k < ng; ++k)
            tangents[k] = Eigen::Vector2d(-gens[k].n.y(), gens[k].n.x());
        const std::size_t nrows = gens[0].rows.size();
        std::vector<Eigen::Vector3d> pts(ng);
        for (std::size_t row = 0; row <= nrows; ++row) {
            for (std::size_t k = 0; k < ng; ++k)
                pts[k] = row < nrows ? gens[k].rows[row] : gens[k].o;
            if (auto ok = tidy_row(pts, tangents); !ok) {
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the axial wall folds over " + where(pts[ok.error_index]) +
                        " (the convergence or the shoulder is too large for the "
                        "tooth's outline there); use a smaller convergence or shoulder");
            }
            for (std::size_t k = 0; k < ng; ++k) {
                Generator& g = gens[k];
                if (row < nrows) {
                    g.rows[row] = pts[k];
                } else if ((pts[k].head<2>() - g.o.head<2>()).squaredNorm() > 0.0) {
                    const auto hit = field.locate(pts[k].head<2>());
                    if (!hit)
                        return make_error(ErrorCode::InvalidInput,
                                          "preparation: the occlusal boundary leaves the occlusal "
                                          "surface " +
                                              where(g.o));
                    g.hit = *hit;
                    g.o = Eigen::Vector3d(pts[k].x(), pts[k].y(), field.height(*hit, zr));
                }
            }
        }
    }
    return assemble(params, cache, shoulder, gens, inserted, zr, delta);
}

// ---------------------------------------------------------------------------------------------
// [SECTION] design(): cap, bands and assembly
// ---------------------------------------------------------------------------------------------

namespace {

struct ChainPoint {
    std::uint32_t id = 0;
    double param = 0.0;  ///< margin index + fraction, increasing along the loop from 0
};

/// Triangulates the band between two closed chains running the same way (counter-clockwise seen
/// from occlusal), `lower` the outer/lower one: advances along whichever chain is behind in
/// parameter, which gives #lower + #upper triangles, all facing outward.
void zipper(const std::vector<ChainPoint>& lower, const std::vector<ChainPoint>& upper,
            double period, PrepRegion region, MeshArrays& mesh, std::vector<PrepRegion>& labels) {
    const std::size_t nl = lower.size(), nu = upper.size();
    auto param = [&](const std::vector<ChainPoint>& c, std::size_t k) {
        return k < c.size() ? c[k].param : c[k - c.size()].param + period;
    };
    std::size_t a = 0, b = 0;
    while (a < nl || b < nu) {
        const double pa = a < nl ? param(lower, a + 1) : 1e300;
        const double pb = b < nu ? param(upper, b + 1) : 1e300;
        const std::uint32_t la = lower[a % nl].id, ub = upper[b % nu].id;
        if (pa <= pb) {
            const std::uint32_t la1 = lower[(a + 1) % nl].id;
            if (la != la1 && la1 != ub && la != ub) {
                mesh.triangles.push_back({la, la1, ub});
                labels.push_back(region);
            }
            ++a;
        } else {
            const std::uint32_t ub1 = upper[(b + 1) % nu].id;
            if (ub != ub1 && la != ub1 && la != ub) {
                mesh.triangles.push_back({la, ub1, ub});
                labels.push_back(region);
            }
            ++b;
        }
    }
}

}  // namespace

Result<PreparationDesign> PreparationDesigner::Impl::assemble(
    const PreparationParams& params, const OutlineCache& cache, const ShoulderShape& shoulder,
    std::vector<Generator>& gens, std::size_t inserted, const std::vector<double>& zr,
    const std::vector<double>& delta) {
    const MarginOutline& outline = *cache.outline;
    const std::size_t nm = outline.loop.size();
    const std::size_t ng = gens.size();
    const double period = static_cast<double>(nm);
    auto where = [&](const Eigen::Vector3d& local) {
        return place(local) + " (" + fmt(local.z() - outline.min_z) +
               " mm above the lowest margin point)";
    };

    // The inner shoulder outline and every wall row must stay star-shaped about the axis: where
    // an offset folds over (a concave outline narrower than the shoulder), the angle turns back.
    {
        std::vector<Eigen::Vector2d> xy(ng);
        const std::size_t rows = gens[0].rows.size();
        for (std::size_t r = 0; r <= rows; ++r) {
            for (std::size_t k = 0; k < ng; ++k)
                xy[k] = r < rows ? gens[k].rows[r].head<2>() : gens[k].o.head<2>();
            int bad = -1;
            const int turns = prep_detail::outline_winding(xy, bad);
            if (turns != 1 || bad >= 0) {
                const Eigen::Vector3d at =
                    r < rows ? gens[static_cast<std::size_t>(std::max(bad, 0))].rows[r]
                             : gens[static_cast<std::size_t>(std::max(bad, 0))].o;
                if (r == 0)
                    return make_error(ErrorCode::InvalidInput,
                                      "preparation: a " + fmt(params.shoulder_width_mm) +
                                          " mm shoulder is wider than the tooth allows " +
                                          where(at) +
                                          ": the inner shoulder outline folds over there; use a "
                                          "narrower shoulder");
                return make_error(
                    ErrorCode::InvalidInput,
                    "preparation: the axial wall folds over " + where(at) +
                        " (the convergence or the shoulder is too large for the tooth's "
                        "outline there); use a smaller convergence or shoulder");
            }
        }
    }
    // The axial wall must stay inside the original tooth: from the middle of each generator's
    // straight wall, the first surface crossing outward along the outline normal is an exit.
    // Every other margin point's generator (the wall between is their interpolation).
    for (std::size_t k = 0, o = 0; k < ng; ++k) {
        const Generator& g = gens[k];
        if (!g.original || o++ % 2) continue;
        const Eigen::Vector3d top = g.rows.size() > 1 ? g.rows[1] : g.o;
        for (double f : {0.5, 0.95}) {
            const Eigen::Vector3d x = (1 - f) * g.rows[0] + f * top;
            // Along the outline normal, a little off it: a ray exactly through a mesh edge (a
            // symmetric tooth) could slip between two triangles.
            const Eigen::Vector2d tg(-g.n.y(), g.n.x());
            const Eigen::Vector3d dir = frame.dir_to_world(
                Eigen::Vector3d(g.n.x() + 0.0123 * tg.x(), g.n.y() + 0.0123 * tg.y(), 0.00567)
                    .normalized());
            const auto hit = tooth_bvh.intersect(frame.to_world(x), dir);
            bool exits = false;
            if (hit) {
                const auto& t = tooth_arrays.triangles[hit->triangle];
                const Eigen::Vector3d& p0 = tooth_arrays.positions[t[0]];
                const Eigen::Vector3d nrm =
                    (tooth_arrays.positions[t[1]] - p0).cross(tooth_arrays.positions[t[2]] - p0);
                exits = nrm.dot(dir) > 0.0;
            }
            if (!exits)
                return make_error(ErrorCode::InvalidInput,
                                  "preparation: the axial wall would leave the tooth " + where(x) +
                                      ": the shoulder is wider than the tooth allows there, or the "
                                      "margin lies above the height of contour; use a narrower "
                                      "shoulder, a smaller convergence or a lower margin");
        }
    }

    // The occlusal cap: the reduced surface cut along the occlusal boundary (the O points).
    std::vector<Eigen::Vector2d> loop(ng);
    std::vector<OcclusalField::Hit> hits(ng);
    for (std::size_t k = 0; k < ng; ++k) {
        loop[k] = gens[k].o.head<2>();
        hits[k] = gens[k].hit;
    }
    auto cap = prep_detail::clip_occlusal_surface(field, loop, hits);
    if (!cap) return cap.error();

    PreparationDesign out;
    out.params = params;
    out.axis = axis;
    const MeshArrays& root = outline.root;
    out.mesh.positions = root.positions;
    out.mesh.triangles = root.triangles;
    out.face_regions.assign(root.triangles.size(), PrepRegion::Root);
    std::vector<Eigen::Vector3d> crown_local;  // axis-frame positions of the vertices added below
    const std::uint32_t first_crown = static_cast<std::uint32_t>(root.positions.size());
    auto add_local = [&](const Eigen::Vector3d& q) {
        out.mesh.positions.push_back(frame.to_world(q));
        crown_local.push_back(q);
        return static_cast<std::uint32_t>(out.mesh.positions.size() - 1);
    };

    // Margin row: the root's boundary vertices.
    std::vector<ChainPoint> prev(nm);
    for (std::size_t i = 0; i < nm; ++i) prev[i] = {outline.loop[i], static_cast<double>(i)};
    out.margin_vertices = outline.loop;
    for (auto v : outline.loop) out.margin_loop.push_back(root.positions[v]);
    out.inner_shoulder_loop.resize(nm);
    std::vector<std::size_t> original_index;  // generator index of each margin point
    for (std::size_t k = 0; k < ng; ++k)
        if (gens[k].original) original_index.push_back(k);
    for (std::size_t i = 0; i < nm; ++i)
        out.inner_shoulder_loop[i] = frame.to_world(gens[original_index[i]].corner);

    // A row's vertices; equal consecutive points (collapsed swallowtails) share one vertex.
    auto add_row = [&](const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& par) {
        const std::size_t n = pts.size();
        std::size_t tail = n;  // the run at the end equal to the first point joins it
        while (tail > 1 && pts[tail - 1] == pts[0]) --tail;
        std::vector<ChainPoint> row(n);
        for (std::size_t k = 0; k < n; ++k) {
            if (k >= tail && k > 0)
                row[k] = {row[0].id, par[k]};
            else if (k > 0 && pts[k] == pts[k - 1])
                row[k] = {row[k - 1].id, par[k]};
            else
                row[k] = {add_local(pts[k]), par[k]};
        }
        return row;
    };
    // Shoulder rows (margin points only), then the wall rows (every generator).
    {
        std::vector<Eigen::Vector2d> tangents(nm);
        std::vector<double> par(nm);
        for (std::size_t i = 0; i < nm; ++i) {
            const Eigen::Vector2d& n = gens[original_index[i]].n;
            tangents[i] = Eigen::Vector2d(-n.y(), n.x());
            par[i] = static_cast<double>(i);
        }
        for (const Eigen::Vector2d& sh : shoulder.rows) {
            std::vector<Eigen::Vector3d> pts(nm);
            for (std::size_t i = 0; i < nm; ++i) pts[i] = gens[original_index[i]].at(sh);
            if (auto ok = tidy_row(pts, tangents); !ok)
                return make_error(ErrorCode::InvalidInput,
                                  "preparation: the shoulder rounding folds over " +
                                      where(pts[ok.error_index]) +
                                      "; use a narrower shoulder or a smaller radius");
            std::vector<ChainPoint> row = add_row(pts, par);
            zipper(prev, row, period, PrepRegion::Shoulder, out.mesh, out.face_regions);
            prev.swap(row);
        }
    }
    const std::size_t nrows = gens[0].rows.size();
    {
        std::vector<double> par(ng);
        for (std::size_t k = 0; k < ng; ++k) par[k] = gens[k].param;
        std::vector<Eigen::Vector3d> pts(ng);
        for (std::size_t r = 0; r < nrows; ++r) {
            for (std::size_t k = 0; k < ng; ++k) pts[k] = gens[k].rows[r];
            std::vector<ChainPoint> row = add_row(pts, par);
            zipper(prev, row, period, r == 0 ? PrepRegion::Shoulder : PrepRegion::Axial, out.mesh,
                   out.face_regions);
            prev.swap(row);
        }
    }

    // Cap vertices: on the original occlusal surface, moved by -reduction (+ smoothing) along the
    // axis, in world coordinates directly so that the reduction is exact.
    const Eigen::Vector3d ez = frame.ez();
    std::vector<std::uint32_t> cap_id(cap->vertices.size());
    double shift_max = 0.0, shift_sum = 0.0;
    for (std::size_t c = 0; c < cap->vertices.size(); ++c) {
        const prep_detail::CapSource& s = cap->vertices[c];
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        double shift = 0.0;
        if (s.top_vertex >= 0) {
            const auto tv = static_cast<std::size_t>(s.top_vertex);
            p = tooth_arrays.positions[field.tooth_vertex()[tv]] +
                (delta[tv] - params.occlusal_reduction_mm) * ez;
            shift = delta[tv];
        } else {
            const auto& t = field.triangles()[s.triangle];
            for (int k = 0; k < 3; ++k) {
                const std::size_t tv = t[static_cast<std::size_t>(k)];
                p += s.bary[k] * (tooth_arrays.positions[field.tooth_vertex()[tv]] +
                                  (delta[tv] - params.occlusal_reduction_mm) * ez);
                shift += s.bary[k] * delta[tv];
            }
        }
        shift_max = std::max(shift_max, std::abs(shift));
        shift_sum += std::abs(shift);
        out.mesh.positions.push_back(p);
        crown_local.push_back(frame.to_local(p));
        cap_id[c] = static_cast<std::uint32_t>(out.mesh.positions.size() - 1);
    }
    (void)zr;
    // The cap boundary in generator parameters.
    std::vector<ChainPoint> cap_chain(cap->boundary.size());
    for (std::size_t c = 0; c < cap->boundary.size(); ++c) {
        const double lp = cap->boundary[c].param;
        const std::size_t k = std::min(static_cast<std::size_t>(std::floor(lp)), ng - 1);
        const double f = lp - static_cast<double>(k);
        const double p0 = gens[k].param, p1 = k + 1 < ng ? gens[k + 1].param : period;
        cap_chain[c] = {cap_id[cap->boundary[c].vertex], p0 + f * (p1 - p0)};
        out.occlusal_boundary_loop.push_back(out.mesh.positions[cap_chain[c].id]);
    }
    zipper(prev, cap_chain, period, PrepRegion::Axial, out.mesh, out.face_regions);
    double occlusal_area = 0.0;
    for (const auto& t : cap->triangles) {
        const std::array<std::uint32_t, 3> tri{cap_id[t[0]], cap_id[t[1]], cap_id[t[2]]};
        out.mesh.triangles.push_back(tri);
        out.face_regions.push_back(PrepRegion::Occlusal);
        occlusal_area += 0.5 * (out.mesh.positions[tri[1]] - out.mesh.positions[tri[0]])
                                   .cross(out.mesh.positions[tri[2]] - out.mesh.positions[tri[0]])
                                   .norm();
    }

    // ---------------------------------------------------------------------------------------------
    // [SECTION] design(): validity checks, pulp, figures
    // ---------------------------------------------------------------------------------------------
    PreparationFigures& fig = out.figures;
    fig.generators = ng;
    fig.inserted_generators = inserted;
    fig.min_abutment_height_mm = 1e300;
    fig.max_abutment_height_mm = -1e300;
    fig.min_wall_height_mm = 1e300;
    for (const Generator& g : gens) {
        const double ab = g.o.z() - g.corner.z();
        fig.min_abutment_height_mm = std::min(fig.min_abutment_height_mm, ab);
        fig.max_abutment_height_mm = std::max(fig.max_abutment_height_mm, ab);
        fig.min_wall_height_mm = std::min(fig.min_wall_height_mm, g.wall_top_z - g.wall_bottom_z);
    }
    fig.occlusal_area_mm2 = occlusal_area;
    fig.original_volume_mm3 = original_volume;
    double v6 = cache.root_volume6;
    for (std::size_t t = root.triangles.size(); t < out.mesh.triangles.size(); ++t) {
        const auto& tri = out.mesh.triangles[t];
        v6 += out.mesh.positions[tri[0]].dot(
            out.mesh.positions[tri[1]].cross(out.mesh.positions[tri[2]]));
    }
    fig.prepared_volume_mm3 = v6 / 6.0;
    fig.removed_volume_mm3 = original_volume - fig.prepared_volume_mm3;
    fig.smoothing_max_shift_mm = shift_max;
    fig.smoothing_mean_shift_mm =
        cap->vertices.empty() ? 0.0 : shift_sum / static_cast<double>(cap->vertices.size());

    if (pulp) {
        PulpClearance pc;
        pc.per_vertex_mm.resize(out.mesh.positions.size());
        std::copy(cache.root_pulp_mm.begin(), cache.root_pulp_mm.end(), pc.per_vertex_mm.begin());
        // Samples: every crown vertex, and points along each generator's wall (its triangles are
        // long, a pulp horn could reach between their vertices).
        std::vector<std::pair<double, Eigen::Vector3d>> samples;  // (approx distance, local point)
        samples.reserve(crown_local.size() + ng * 16);
        for (std::size_t v = 0; v < crown_local.size(); ++v) {
            const double d = pulp->approx(crown_local[v]);
            pc.per_vertex_mm[first_crown + v] =
                static_cast<float>(std::clamp(d, 0.0, pulp->reach()));
            samples.emplace_back(d, crown_local[v]);
        }
        for (const Generator& g : gens) {
            const Eigen::Vector3d top = g.rows.size() > 1 ? g.rows[1] : g.o;
            const int ns = std::max(1, static_cast<int>(std::ceil((top - g.rows[0]).norm() / 0.2)));
            for (int s = 1; s < ns; ++s) {
                const Eigen::Vector3d x =
                    g.rows[0] + (top - g.rows[0]) * (static_cast<double>(s) / ns);
                samples.emplace_back(pulp->approx(x), x);
            }
        }
        // The nearest few by the grid, then exactly.
        const std::size_t K = std::min<std::size_t>(64, samples.size());
        std::nth_element(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(K - 1),
                         samples.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
        double best = 1e300;
        Eigen::Vector3d best_p = Eigen::Vector3d::Zero();
        for (std::size_t k = 0; k < K; ++k) {
            const double d = pulp->exact(frame.to_world(samples[k].second));
            if (d < best) {
                best = d;
                best_p = samples[k].second;
            }
        }
        pc.min_thickness_mm = best;
        pc.where = frame.to_world(best_p);
        // Its region: below the wall bottom of its generator the shoulder, on the cap occlusal.
        double best_rim = 1e300;
        const Generator* near = &gens[0];
        for (const Generator& g : gens) {
            const double dd = (g.corner.head<2>() - best_p.head<2>()).norm();
            if (dd < best_rim) {
                best_rim = dd;
                near = &g;
            }
        }
        const double inward = (near->corner.head<2>() - best_p.head<2>()).dot(near->n);
        const double o_inward = (near->corner.head<2>() - near->o.head<2>()).dot(near->n);
        if (inward >= o_inward - 1e-6)
            pc.region = PrepRegion::Occlusal;
        else if (best_p.z() <= near->wall_bottom_z + 1e-6)
            pc.region = PrepRegion::Shoulder;
        else
            pc.region = PrepRegion::Axial;
        const std::string side = place(best_p);
        pc.place = side + (pc.region == PrepRegion::Occlusal ? " pulp horn"
                           : pc.region == PrepRegion::Axial  ? " axial wall"
                                                             : " shoulder");
        for (std::size_t v = 0; v < pc.per_vertex_mm.size(); ++v)
            if (pc.per_vertex_mm[v] < pc.warning_threshold_mm) ++pc.vertices_below_warning;
        if (best < 0.0)
            return make_error(
                ErrorCode::InvalidInput,
                "preparation: the design opens the pulp at the " + pc.place + " (" + fmt(-best) +
                    " mm into the pulp, " + fmt(best_p.z() - outline.min_z) +
                    " mm above the lowest margin point); " +
                    (pc.region == PrepRegion::Occlusal
                         ? "reduce the occlusal reduction by at least " + fmt(-best + 0.05) + " mm"
                         : std::string("use a narrower shoulder or a smaller convergence")));
        if (best < pc.warning_threshold_mm)
            out.report.warn("remaining dentine over the pulp is " + fmt(best) + " mm at the " +
                            pc.place + ", below " + fmt(pc.warning_threshold_mm) + " mm");
        out.pulp = std::move(pc);
    }
    return out;
}

}  // namespace crownprep::geo
