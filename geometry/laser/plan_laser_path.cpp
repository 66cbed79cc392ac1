// Laser path planning: see plan_laser_path.h for the method.
//
// [SECTION] Reach: floors, removal and unreachable volume per beam direction
// [SECTION] LaserPlanner::create (direction choice, the column model)
// [SECTION] Layer fields: need, finished columns, clearance
// [SECTION] Contours: marching squares on the clearance field, split by pass count
// [SECTION] Hatch: lines, pieces of equal count, strokes
// [SECTION] Order
// [SECTION] LaserPlanner::plan (the layer loop)

#include "geometry/laser/plan_laser_path.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>

#include "geometry/evaluate/surface_distance.h"
#include "geometry/laser/ablation_simulator.h"
#include "geometry/laser/detail/columns.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

using laser_detail::BeamFrame;
using laser_detail::ColumnGrid;
using laser_detail::ColumnIntervals;
using laser_detail::DoseField;
using laser_detail::MaterialColumns;
using laser_detail::Segment;
using laser_detail::Track;

namespace {

constexpr float kNoFloor = -std::numeric_limits<float>::infinity();

// =============================================================================================
// [SECTION] Reach
// =============================================================================================

/// The design's first surface seen from the source in each column (its floor), or -inf.
std::vector<float> floors_of(const ColumnIntervals& design, std::size_t n) {
    std::vector<float> floor(n, kNoFloor);
    for (std::size_t c = 0; c < n; ++c)
        if (design.count(c)) floor[c] = design.top(c, 0);
    return floor;
}

struct ReachStats {
    double removal_mm3 = 0.0;
    double unreachable_mm3 = 0.0;
};

/// Removal (original material above the floor) and unreachable (original material below the
/// floor that the design does not keep) volumes.
ReachStats reach_stats(const ColumnIntervals& tooth, const ColumnIntervals& design,
                       const ColumnGrid& grid) {
    ReachStats s;
    const double area = grid.pitch * grid.pitch;
    for (std::size_t c = 0; c < grid.size(); ++c) {
        const double floor = design.count(c) ? double(design.top(c, 0)) : -1e300;
        for (std::uint32_t k = 0; k < tooth.count(c); ++k) {
            const double top = tooth.top(c, k), bot = tooth.bottom(c, k);
            if (top > floor) s.removal_mm3 += (top - std::max(bot, floor)) * area;
            if (bot < floor) {
                const double t = std::min(top, floor);
                double below = t - bot;
                for (std::uint32_t q = 0; q < design.count(c); ++q) {
                    const double lo = std::max(bot, double(design.bottom(c, q)));
                    const double hi = std::min(t, double(design.top(c, q)));
                    if (hi > lo) below -= hi - lo;
                }
                // Slivers thinner than a micrometre are meshing noise where the two surfaces
                // coincide, not material.
                if (below > 1e-3) s.unreachable_mm3 += below * area;
            }
        }
    }
    return s;
}

struct Meshes {
    MeshArrays original, prepared, enamel;
    bool have_enamel = false;
};

Result<ReachStats> reach_for(const Meshes& m, const Eigen::Vector3d& beam, double pitch) {
    const BeamFrame frame = laser_detail::make_frame(beam, Eigen::Vector3d::Zero());
    const BoundingBox box = laser_detail::frame_bounds(m.original, frame);
    auto grid = laser_detail::grid_covering(box.min.head<2>(), box.max.head<2>(), pitch, 2 * pitch);
    if (!grid) return grid.error();
    auto T = laser_detail::cast_columns(m.original, frame, *grid);
    if (!T) return T.error();
    auto P = laser_detail::cast_columns(m.prepared, frame, *grid);
    if (!P) return P.error();
    return reach_stats(*T, *P, *grid);
}

/// Rotates `axis_dir` by `tilt` towards azimuth `azimuth` (about a fixed perpendicular pair).
Eigen::Vector3d tilted(const Eigen::Vector3d& axis_dir, double tilt, double azimuth) {
    const BeamFrame f = laser_detail::make_frame(-axis_dir, Eigen::Vector3d::Zero());
    const Eigen::Vector3d side = std::cos(azimuth) * f.u + std::sin(azimuth) * f.v;
    return (std::cos(tilt) * axis_dir + std::sin(tilt) * side).normalized();
}

/// In a column without design (the overhang of a bulge beyond the margin) cutting deeper harms
/// nothing, while a skin left there is residual: the model counts all its material as enamel, the
/// slower tissue, so the job removes it even where the simulator's column, between the model's,
/// meets more enamel than they do. Where the CBCT's enamel surface runs along the beam (the
/// bulge's underside) enamel and dentine alternate from one 20 um column to the next, and a
/// column that stays in enamel for 0.8 mm falls 0.4 mm behind neighbours planned as dentine
/// (measured: the floating skins of up to 0.45 mm on the sample's bulge all went).
/// Without enamel anywhere (no mesh, no shell) there is none for a column between the model's to
/// meet, and counting a column's material as enamel would only double its dose: nothing changes.
void model_floorless_columns_as_enamel(MaterialColumns& cols, const std::vector<float>& floor) {
    if (std::none_of(cols.segments.begin(), cols.segments.end(),
                     [](const Segment& s) { return s.tissue == Tissue::Enamel; }))
        return;
    for (std::size_t c = 0; c < floor.size(); ++c)
        if (!(floor[c] > kNoFloor))
            for (std::uint32_t s = cols.offset[c]; s < cols.offset[c + 1]; ++s)
                cols.segments[s].tissue = Tissue::Enamel;
}

/// LaserPlanOptions::junction_guard_cells: where a column within `radius_cells` is dentine at
/// the same height, an enamel column's material there counts as dentine. The pits the dentine
/// side runs into lie between the model's columns (it samples the junction at its own), so no
/// cap of the model's can stop them at the floor; counted at the faster rate the junction's dose
/// never runs the dentine ahead, and its enamel lags instead (residual, which a finishing job can
/// take, where an over-cut is lost tooth).
void count_junctions_as_dentine(MaterialColumns& cols, int radius_cells) {
    const ColumnGrid& g = cols.grid;
    const std::vector<Segment> orig = cols.segments;
    const std::vector<std::uint32_t> off = cols.offset;
    // The neighbours within radius_cells + 1/2 columns.
    std::vector<std::pair<int, int>> disk;
    for (int dj = -radius_cells; dj <= radius_cells; ++dj)
        for (int di = -radius_cells; di <= radius_cells; ++di)
            if ((di || dj) && di * di + dj * dj <= radius_cells * radius_cells + radius_cells)
                disk.push_back({di, dj});
    // The parts of `seg` (enamel, column (i, j)) where a neighbour is dentine, top first.
    std::vector<std::pair<float, float>> dentine;
    const auto dentine_beside = [&](const Segment& seg, int i, int j) {
        dentine.clear();
        for (const auto& [di, dj] : disk) {
            const int ni = i + di, nj = j + dj;
            if (ni < 0 || nj < 0 || ni >= g.na || nj >= g.nb) continue;
            const std::size_t n = g.index(ni, nj);
            for (std::uint32_t t = off[n]; t < off[n + 1]; ++t)
                if (orig[t].tissue == Tissue::Dentine && orig[t].top > seg.bottom &&
                    orig[t].bottom < seg.top)
                    dentine.push_back(
                        {std::min(seg.top, orig[t].top), std::max(seg.bottom, orig[t].bottom)});
        }
        std::sort(dentine.begin(), dentine.end(),
                  [](const auto& x, const auto& y) { return x.first > y.first; });
    };
    std::vector<Segment> out;
    out.reserve(orig.size() + orig.size() / 4);
    for (int j = 0; j < g.nb; ++j)
        for (int i = 0; i < g.na; ++i) {
            const std::size_t c = g.index(i, j);
            const std::size_t first = out.size();
            for (std::uint32_t s = off[c]; s < off[c + 1]; ++s) {
                const Segment seg = orig[s];
                if (seg.tissue == Tissue::Enamel) dentine_beside(seg, i, j);
                if (seg.tissue != Tissue::Enamel || dentine.empty()) {
                    append_segment(out, first, seg);
                    continue;
                }
                float h = seg.top;
                for (const auto& [top, bottom] : dentine) {
                    if (bottom >= h) continue;
                    if (top < h) append_segment(out, first, {h, top, Tissue::Enamel});
                    append_segment(out, first, {std::min(h, top), bottom, Tissue::Dentine});
                    h = bottom;
                }
                append_segment(out, first, {h, seg.bottom, Tissue::Enamel});
            }
            cols.offset[c] = std::uint32_t(first);
        }
    cols.offset[g.size()] = std::uint32_t(out.size());
    cols.segments = std::move(out);
    cols.reset_live();
}

/// The material that is left, as untouched columns: each column's segments from its live one
/// on, the first cut to its live top (what a rebuild such as count_junctions_as_dentine, which
/// starts every column afresh, must start from).
MaterialColumns live_material(const MaterialColumns& cols) {
    MaterialColumns out;
    out.grid = cols.grid;
    const std::size_t n = cols.grid.size();
    out.offset.assign(n + 1, 0);
    out.segments.reserve(cols.segments.size());
    for (std::size_t c = 0; c < n; ++c) {
        const std::size_t first = out.segments.size();
        for (std::uint32_t s = cols.cursor[c]; s < cols.offset[c + 1]; ++s) {
            Segment seg = cols.segments[s];
            if (s == cols.cursor[c]) seg.top = cols.live_top[c];
            append_segment(out.segments, first, seg);
        }
        out.offset[c] = std::uint32_t(first);
    }
    out.offset[n] = std::uint32_t(out.segments.size());
    out.reset_live();
    return out;
}

Result<void> check_mesh(const MeshArrays& m, const char* name) {
    if (m.triangles.empty())
        return Error{ErrorCode::InvalidInput,
                     std::string("laser planner: the ") + name + " mesh has no triangles"};
    for (std::size_t v = 0; v < m.positions.size(); ++v)
        if (!m.positions[v].allFinite())
            return Error{ErrorCode::InvalidInput, std::string("laser planner: ") + name +
                                                      " vertex " + std::to_string(v) +
                                                      " is not finite"};
    return {};
}

}  // namespace

struct LaserPlanner::Impl {
    LaserPlanOptions options;
    Axis axis;
    Eigen::Vector3d beam = -Eigen::Vector3d::UnitZ();
    BeamFrame frame;
    MaterialColumns columns;
    std::vector<float> floor;
    std::unique_ptr<TriangleBvh> original_bvh;  ///< how far a mark beyond the material may go
    MeshArrays original;                        ///< the soup original_bvh indexes
    double removal_mm3 = 0.0, unreachable_mm3 = 0.0, axis_unreachable_mm3 = 0.0;
};

LaserPlanner::LaserPlanner() : impl_(std::make_unique<Impl>()) {}
LaserPlanner::LaserPlanner(LaserPlanner&&) noexcept = default;
LaserPlanner& LaserPlanner::operator=(LaserPlanner&&) noexcept = default;
LaserPlanner::~LaserPlanner() = default;

Eigen::Vector3d LaserPlanner::beam_direction() const {
    return impl_->beam;
}
double LaserPlanner::tilt_rad() const {
    return std::acos(std::clamp(-impl_->beam.dot(impl_->axis.direction), -1.0, 1.0));
}
double LaserPlanner::removal_volume_mm3() const {
    return impl_->removal_mm3;
}
double LaserPlanner::unreachable_mm3() const {
    return impl_->unreachable_mm3;
}
double LaserPlanner::axis_unreachable_mm3() const {
    return impl_->axis_unreachable_mm3;
}
double LaserPlanner::grid_mm() const {
    return impl_->columns.grid.pitch;
}

// =============================================================================================
// [SECTION] LaserPlanner::create
// =============================================================================================

Result<LaserPlanner> LaserPlanner::create(const TriMesh& original, const TriMesh& prepared,
                                          const Axis& axis, const LaserPlanOptions& options,
                                          const TriMesh* enamel, Report* report,
                                          const Progress& progress) {
    if (auto ok = validate(options.material); !ok) return ok.error();
    if (!(options.grid_mm >= 0) || !std::isfinite(options.grid_mm) ||
        (options.grid_mm > 0 && (options.grid_mm < 0.002 || options.grid_mm > 0.2)))
        return Error{ErrorCode::InvalidInput,
                     "laser planner: grid_mm = " + std::to_string(options.grid_mm) +
                         " is outside [0.002, 0.2] (0 = automatic)"};
    if (!(options.cone_half_angle_rad >= 0) || !(options.cone_half_angle_rad <= 1.2))
        return Error{ErrorCode::InvalidInput,
                     "laser planner: cone_half_angle_rad must be within [0, 1.2] (0°-69°)"};
    if (!axis.direction.allFinite() || !axis.origin.allFinite() || !(axis.direction.norm() > 1e-9))
        return Error{ErrorCode::InvalidInput,
                     "laser planner: the axis needs a finite origin and a non-zero direction"};
    Meshes m;
    m.original = to_arrays(original);
    m.prepared = to_arrays(prepared);
    if (auto ok = check_mesh(m.original, "original"); !ok) return ok.error();
    if (auto ok = check_mesh(m.prepared, "prepared"); !ok) return ok.error();
    if (enamel) {
        m.enamel = to_arrays(*enamel);
        if (auto ok = check_mesh(m.enamel, "enamel"); !ok) return ok.error();
        m.have_enamel = true;
    }
    LaserPlanner planner;
    Impl& im = *planner.impl_;
    im.options = options;
    im.axis = axis;
    im.axis.direction.normalize();
    const double pitch = options.grid_mm > 0 ? options.grid_mm : line_spacing_mm(LaserParameters{});

    // The axis first; search the cone only when it leaves material the design does not keep
    // below the design's surface (an undercut along the axis).
    const double coarse = 0.1;
    Eigen::Vector3d beam = -im.axis.direction;
    auto at_axis = reach_for(m, beam, coarse);
    if (!at_axis) return at_axis.error();
    if (!(at_axis->removal_mm3 > 1e-6))
        return Error{ErrorCode::InvalidInput,
                     "laser planner: the prepared tooth removes nothing from the original (is it "
                     "the same mesh, or is it larger?)"};
    const auto tolerance = [](const ReachStats& s) { return std::max(0.01, 1e-3 * s.removal_mm3); };
    im.axis_unreachable_mm3 = at_axis->unreachable_mm3;
    if (at_axis->unreachable_mm3 > tolerance(*at_axis) && options.search_direction &&
        options.cone_half_angle_rad > 0) {
        progress.report(0.05, "searching the beam direction");
        struct Candidate {
            double tilt, azimuth, unreachable;
        };
        Candidate best{0.0, 0.0, at_axis->unreachable_mm3};
        const double cone = options.cone_half_angle_rad;
        const double step = std::min(2.5 * std::numbers::pi / 180.0, cone / 2);
        const auto consider = [&](double tilt, double az) -> Result<void> {
            if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
            tilt = std::clamp(tilt, 0.0, cone);
            auto r = reach_for(m, -tilted(im.axis.direction, tilt, az), coarse);
            if (!r) return r.error();
            if (r->unreachable_mm3 < best.unreachable - 1e-9 ||
                (std::abs(r->unreachable_mm3 - best.unreachable) <= 1e-9 && tilt < best.tilt))
                best = {tilt, az, r->unreachable_mm3};
            return {};
        };
        for (double tilt = step; tilt <= cone + 1e-12; tilt += step)
            for (int k = 0; k < 12; ++k)
                if (auto ok = consider(tilt, k * std::numbers::pi / 6); !ok) return ok.error();
        // Pattern search around the best, halving the steps.
        double dt = step / 2, da = std::numbers::pi / 12;
        for (int it = 0; it < 5 && best.unreachable > 0; ++it, dt /= 2, da /= 2) {
            const Candidate c = best;
            for (const auto& [t, a] :
                 {std::pair{c.tilt + dt, c.azimuth}, std::pair{c.tilt - dt, c.azimuth},
                  std::pair{c.tilt, c.azimuth + da}, std::pair{c.tilt, c.azimuth - da}})
                if (auto ok = consider(t, a); !ok) return ok.error();
        }
        beam = -tilted(im.axis.direction, best.tilt, best.azimuth);
    }
    im.beam = beam.normalized();

    // The column model at the planner's pitch.
    progress.report(0.1, "modelling the tooth along the beam");
    const Eigen::Vector3d centre = bounding_box(original).center();
    im.frame = laser_detail::make_frame(im.beam, centre);
    // The dentine core (a signed distance field of the whole tooth, the largest single cost
    // here) depends only on the tooth and the frame: it is computed on a second thread while
    // this one casts the design and the original and builds the BVH.
    const bool want_core = !m.have_enamel && options.material.enamel_thickness_mm > 0;
    std::optional<Result<MeshArrays>> core;
    std::jthread core_worker;
    if (want_core)
        core_worker = std::jthread([&] {
            core.emplace(laser_detail::dentine_core(
                original, im.frame, options.material.enamel_thickness_mm,
                -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()));
        });
    const BoundingBox box = laser_detail::frame_bounds(m.original, im.frame);
    auto grid = laser_detail::grid_covering(box.min.head<2>(), box.max.head<2>(), pitch, 0.1);
    if (!grid) return grid.error();
    auto P = laser_detail::cast_columns(m.prepared, im.frame, *grid, progress);
    if (!P) return P.error();
    if (P->odd_columns && report)
        report->warn(std::to_string(P->odd_columns) +
                     " beam column(s) crossed the prepared tooth an odd number of times (is it "
                     "closed?)");
    im.floor = floors_of(*P, grid->size());
    auto T = laser_detail::cast_columns(m.original, im.frame, *grid);
    if (!T) return T.error();
    {
        const ReachStats fine = reach_stats(*T, *P, *grid);
        im.removal_mm3 = fine.removal_mm3;
        im.unreachable_mm3 = fine.unreachable_mm3;
        if (report && fine.unreachable_mm3 > tolerance(fine)) {
            std::ostringstream msg;
            msg.precision(3);
            msg << "laser planner: " << fine.unreachable_mm3
                << " mm³ of the removal cannot be reached without cutting through the design "
                   "(undercut beyond the "
                << options.cone_half_angle_rad * 180 / std::numbers::pi
                << "° cone about the axis); it will remain";
            report->warn(msg.str());
        }
    }
    im.original_bvh = std::make_unique<TriangleBvh>(m.original);
    // Enamel matters only where the job goes: from the lowest floor up.
    double h_low = std::numeric_limits<double>::infinity();
    for (float f : im.floor)
        if (f > kNoFloor) h_low = std::min(h_low, double(f));
    laser_detail::TissueSource tissue;
    tissue.enamel = m.have_enamel ? &m.enamel : nullptr;
    tissue.enamel_thickness_mm = options.material.enamel_thickness_mm;
    tissue.h_min = std::isfinite(h_low) ? h_low - 0.5 : box.min.z();
    if (want_core) {
        core_worker.join();
        if (!*core) return core->error();
        tissue.core = &**core;
    }
    auto cols = laser_detail::build_material_columns(m.original, &original, im.frame, *grid, tissue,
                                                     report, progress, &*T);
    if (!cols) return cols.error();
    im.columns = std::move(*cols);
    if (options.junction_guard_cells > 0)
        count_junctions_as_dentine(im.columns, std::min(options.junction_guard_cells, 8));
    model_floorless_columns_as_enamel(im.columns, im.floor);
    im.original = std::move(m.original);
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    return planner;
}

Result<LaserPlanner> LaserPlanner::create_finishing(const AblationSimulator& state,
                                                    const TriMesh& prepared, const Axis& axis,
                                                    const LaserPlanOptions& options,
                                                    const Progress& progress) {
    if (auto ok = validate(options.material); !ok) return ok.error();
    if (!axis.direction.allFinite() || !axis.origin.allFinite() || !(axis.direction.norm() > 1e-9))
        return Error{ErrorCode::InvalidInput,
                     "laser planner: the axis needs a finite origin and a non-zero direction"};
    const MeshArrays design = to_arrays(prepared);
    if (auto ok = check_mesh(design, "prepared"); !ok) return ok.error();
    LaserPlanner planner;
    Impl& im = *planner.impl_;
    im.options = options;
    im.axis = axis;
    im.axis.direction.normalize();
    im.frame = state.frame();
    im.beam = -im.frame.w;
    im.columns = live_material(state.columns());
    const ColumnGrid& grid = im.columns.grid;
    auto P = laser_detail::cast_columns(design, im.frame, grid, progress);
    if (!P) return P.error();
    im.floor = floors_of(*P, grid.size());
    // Marks beyond the material stay within half a spot of what is there now. (Bounded by the
    // original tooth instead, as the main job is, the overscan beside the patches left reaches
    // over columns cut down since; measured on the pipeline's CBCT case, 3 rounds: residual max
    // 0.33 -> 0.37 mm, over-ablation max 0.050 -> 0.064 mm.)
    auto surface = state.surface(progress);
    if (!surface) return surface.error();
    im.original = std::move(*surface);
    im.original_bvh = std::make_unique<TriangleBvh>(im.original);
    double left = 0.0;
    for (std::size_t c = 0; c < grid.size(); ++c)
        if (!im.columns.empty(c)) left += im.columns.thickness_above(c, im.floor[c]);
    im.removal_mm3 = left * grid.pitch * grid.pitch;
    if (options.junction_guard_cells > 0)
        count_junctions_as_dentine(im.columns, std::min(options.junction_guard_cells, 8));
    model_floorless_columns_as_enamel(im.columns, im.floor);
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    return planner;
}

// =============================================================================================
// [SECTION] Layer fields
// =============================================================================================

namespace {

constexpr std::uint16_t kCodeCount = 0x1fff;     ///< hatch count (clamped)
constexpr std::uint16_t kCodeOverscan = 0x2000;  ///< marked only within half a spot of material
constexpr std::uint16_t kCodeFar = 0x4000;       ///< the design's floor is two layers or more below

/// Per-layer working arrays over the column grid.
struct LayerFields {
    std::vector<float> need;
    std::vector<float> allow;  ///< passes to the floor where it is this layer's target, else inf
    std::vector<float> need_capped;
    std::vector<std::uint8_t> last;        ///< the column's floor lies in this layer's slab
    std::vector<std::uint8_t> stale;       ///< consumed since its allow was counted
    std::vector<std::uint8_t> row_marked;  ///< a hatch count within two columns along the row
    std::vector<float> dist;      ///< distance (mm) to the nearest finished wall column's edge
    std::vector<float> dist_low;  ///< ... to the nearest finished floor column's edge
    std::vector<std::uint8_t> finished;
    std::vector<std::uint8_t> top_enamel;  ///< the live top is enamel (where need was counted)
    std::vector<std::int32_t> hatch_count;
    std::vector<std::int32_t> hatch_base;  ///< before the overscan
    std::vector<std::int32_t> hatch_ring;  ///< after its first ring
    std::vector<std::uint16_t> code;       ///< count | kCodeOverscan | kCodeFar, for sampling
    std::vector<double> near_d;            ///< overscan columns: distance to the original (mm)
    std::vector<std::uint32_t> near_t;     ///< ... and its nearest triangle
    // Active rectangle (columns with need >= 0.5), inclusive; empty when i1 < i0.
    int i0 = 0, i1 = -1, j0 = 0, j1 = -1;
};

struct Rect {
    int i0 = std::numeric_limits<int>::max(), i1 = -1, j0 = std::numeric_limits<int>::max(),
        j1 = -1;
    void add(int i, int j) {
        i0 = std::min(i0, i);
        i1 = std::max(i1, i);
        j0 = std::min(j0, j);
        j1 = std::max(j1, j);
    }
    void add(const Rect& r) {
        i0 = std::min(i0, r.i0);
        i1 = std::max(i1, r.i1);
        j0 = std::min(j0, r.j0);
        j1 = std::max(j1, r.j1);
    }
    bool empty() const { return i1 < i0; }
};

/// Coarse occupancy of the column grid in blocks of kBlock x kBlock columns. A wall layer's work
/// is a ring a few tenths of a millimetre wide whose bounding rectangle is the whole tooth; the
/// layer loops visit only flagged blocks (a superset of the columns that can change), so their
/// cost follows the ring's area, not the rectangle's. The dilations below rely on kBlock >= 4
/// (the widest neighbourhood a layer field reads is four columns).
constexpr int kBlock = 8;
constexpr int kWeightBins = 1024;

struct BlockMask {
    int nbi = 0, nbj = 0;
    std::vector<std::uint8_t> on;

    void reset(const ColumnGrid& g, std::uint8_t value) {
        nbi = (g.na + kBlock - 1) / kBlock;
        nbj = (g.nb + kBlock - 1) / kBlock;
        on.assign(std::size_t(nbi) * std::size_t(nbj), value);
    }
    std::size_t block(int bi, int bj) const {
        return std::size_t(bi) + std::size_t(nbi) * std::size_t(bj);
    }
    bool at(int i, int j) const { return on[block(i / kBlock, j / kBlock)] != 0; }
    /// Grown by one block in each direction (8-neighbourhood).
    BlockMask dilated() const {
        BlockMask d = *this;
        for (int bj = 0; bj < nbj; ++bj)
            for (int bi = 0; bi < nbi; ++bi) {
                if (!on[block(bi, bj)]) continue;
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di) {
                        const int a = bi + di, b = bj + dj;
                        if (a >= 0 && b >= 0 && a < nbi && b < nbj) d.on[block(a, b)] = 1;
                    }
            }
        return d;
    }
};

/// Calls f(bi, bj, ia, ib, ja, jb, chunk) for every flagged block meeting `r`, with the block's
/// columns clipped to r (inclusive ranges); `threads` workers take block rows one at a time as
/// they finish the last (a wall layer's ring or an occlusal blob loads rows unevenly), so each
/// column belongs to one worker (chunk: the worker's index).
template <class F>
void for_each_block(const BlockMask& m, const Rect& r, int threads, F&& f) {
    if (r.empty()) return;
    const int bj0 = r.j0 / kBlock, bj1 = r.j1 / kBlock, bi0 = r.i0 / kBlock, bi1 = r.i1 / kBlock;
    const int rows = bj1 - bj0 + 1;
    const auto row = [&](int bj, std::size_t chunk) {
        const int ja = std::max(r.j0, bj * kBlock), jb = std::min(r.j1, bj * kBlock + kBlock - 1);
        for (int bi = bi0; bi <= bi1; ++bi) {
            if (!m.on[m.block(bi, bj)]) continue;
            f(bi, bj, std::max(r.i0, bi * kBlock), std::min(r.i1, bi * kBlock + kBlock - 1), ja, jb,
              chunk);
        }
    };
    const int workers = std::max(1, std::min(threads, rows));
    std::atomic<int> next{0};
    laser_detail::parallel_chunks_indexed(
        std::size_t(workers), workers, [&](std::size_t, std::size_t, std::size_t chunk) {
            for (int q = next.fetch_add(1, std::memory_order_relaxed); q < rows;
                 q = next.fetch_add(1, std::memory_order_relaxed))
                row(bj0 + q, chunk);
        });
}

/// Calls f(i, j) for every column of `r` in a flagged block (in parallel, see for_each_block).
template <class F>
void for_each_flagged(const BlockMask& m, const Rect& r, int threads, F&& f) {
    for_each_block(m, r, threads, [&](int, int, int ia, int ib, int ja, int jb, std::size_t) {
        for (int j = ja; j <= jb; ++j)
            for (int i = ia; i <= ib; ++i) f(i, j);
    });
}

/// As for_each_flagged, for an f(i, j) that also writes the columns within kBlock rows of
/// (i, j): block rows are visited in three rounds (index mod 3), each round's rows in parallel,
/// so no two workers ever write the same row at once.
template <class F>
void for_each_flagged_spilling(const BlockMask& m, const Rect& r, int threads, F&& f) {
    if (r.empty()) return;
    const int bj0 = r.j0 / kBlock, bj1 = r.j1 / kBlock, bi0 = r.i0 / kBlock, bi1 = r.i1 / kBlock;
    for (int round = 0; round < 3; ++round) {
        const std::size_t rows = std::size_t(std::max(0, (bj1 - bj0 - round) / 3 + 1));
        laser_detail::parallel_chunks(rows, threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t q = b; q < e; ++q) {
                const int bj = bj0 + round + 3 * int(q);
                if (bj > bj1) continue;
                const int ja = std::max(r.j0, bj * kBlock),
                          jb = std::min(r.j1, bj * kBlock + kBlock - 1);
                for (int bi = bi0; bi <= bi1; ++bi) {
                    if (!m.on[m.block(bi, bj)]) continue;
                    const int ia = std::max(r.i0, bi * kBlock),
                              ib = std::min(r.i1, bi * kBlock + kBlock - 1);
                    for (int j = ja; j <= jb; ++j)
                        for (int i = ia; i <= ib; ++i) f(i, j);
                }
            }
        });
    }
}

// =============================================================================================
// [SECTION] Contours
// =============================================================================================

/// Iso-lines {phi = 0} over the cells of rect whose four corners pass `mask`, chained into
/// polylines (closed ones repeat their first point at the end). Coordinates are frame (a, b).
/// `blocks` flags (at least) every block holding a column that passes `mask`.
template <class Phi, class Mask>
std::vector<std::vector<Eigen::Vector2d>> iso_lines(const ColumnGrid& g, const Rect& r, Phi&& phi,
                                                    Mask&& mask, const BlockMask& blocks) {
    // Edge keys: 2·index(i, j) for the edge (i,j)-(i+1,j), 2·index(i, j) + 1 for (i,j)-(i,j+1).
    struct Seg {
        std::uint64_t e0, e1;
    };
    std::vector<Seg> segs;
    std::unordered_map<std::uint64_t, Eigen::Vector2d> where;
    const auto point_on = [&](int i, int j, int di, int dj) {
        const double f0 = phi(i, j), f1 = phi(i + di, j + dj);
        const double t = std::clamp(f0 / (f0 - f1), 0.0, 1.0);
        return Eigen::Vector2d(g.a(i) + t * di * g.pitch, g.b(j) + t * dj * g.pitch);
    };
    const auto key = [&](int i, int j, int vertical) {
        return 2 * std::uint64_t(g.index(i, j)) + std::uint64_t(vertical);
    };
    for (int j = std::max(r.j0, 0); j < std::min(r.j1, g.nb - 1); ++j)
        for (int i = std::max(r.i0, 0); i < std::min(r.i1, g.na - 1); ++i) {
            if (!blocks.at(i, j)) {  // the cell's corner (i, j) fails the mask: skip the block
                i = (i / kBlock) * kBlock + kBlock - 1;
                continue;
            }
            if (!mask(i, j) || !mask(i + 1, j) || !mask(i, j + 1) || !mask(i + 1, j + 1)) continue;
            const double v00 = phi(i, j), v10 = phi(i + 1, j), v01 = phi(i, j + 1),
                         v11 = phi(i + 1, j + 1);
            const int code = (v00 >= 0) | ((v10 >= 0) << 1) | ((v11 >= 0) << 2) | ((v01 >= 0) << 3);
            if (code == 0 || code == 15) continue;
            // Edges: bottom (i,j)-(i+1,j), right (i+1,j)-(i+1,j+1), top (i,j+1)-(i+1,j+1),
            // left (i,j)-(i,j+1).
            const std::uint64_t eb = key(i, j, 0), er = key(i + 1, j, 1), et = key(i, j + 1, 0),
                                el = key(i, j, 1);
            const auto need_point = [&](std::uint64_t e) {
                if (where.count(e)) return;
                if (e == eb)
                    where[e] = point_on(i, j, 1, 0);
                else if (e == er)
                    where[e] = point_on(i + 1, j, 0, 1);
                else if (e == et)
                    where[e] = point_on(i, j + 1, 1, 0);
                else
                    where[e] = point_on(i, j, 0, 1);
            };
            const auto add = [&](std::uint64_t a, std::uint64_t b) {
                need_point(a);
                need_point(b);
                segs.push_back({a, b});
            };
            const double centre = 0.25 * (v00 + v10 + v01 + v11);
            switch (code) {
                case 1:
                case 14:
                    add(el, eb);
                    break;
                case 2:
                case 13:
                    add(eb, er);
                    break;
                case 3:
                case 12:
                    add(el, er);
                    break;
                case 4:
                case 11:
                    add(er, et);
                    break;
                case 6:
                case 9:
                    add(eb, et);
                    break;
                case 7:
                case 8:
                    add(el, et);
                    break;
                case 5:  // v00, v11 inside
                    if (centre >= 0) {
                        add(el, et);
                        add(eb, er);
                    } else {
                        add(el, eb);
                        add(er, et);
                    }
                    break;
                case 10:  // v10, v01 inside
                    if (centre >= 0) {
                        add(el, eb);
                        add(er, et);
                    } else {
                        add(el, et);
                        add(eb, er);
                    }
                    break;
                default:
                    break;
            }
        }
    // Chain segments through their shared edge keys.
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> at;
    for (std::uint32_t s = 0; s < segs.size(); ++s) {
        at[segs[s].e0].push_back(s);
        at[segs[s].e1].push_back(s);
    }
    std::vector<char> used(segs.size(), 0);
    std::vector<std::vector<Eigen::Vector2d>> out;
    const auto other = [&](std::uint32_t s, std::uint64_t e) {
        return segs[s].e0 == e ? segs[s].e1 : segs[s].e0;
    };
    const auto next_unused = [&](std::uint64_t e) -> std::int64_t {
        for (std::uint32_t s : at[e])
            if (!used[s]) return s;
        return -1;
    };
    for (std::uint32_t s0 = 0; s0 < segs.size(); ++s0) {
        if (used[s0]) continue;
        used[s0] = 1;
        std::vector<std::uint64_t> keys{segs[s0].e0, segs[s0].e1};
        for (std::uint64_t e = segs[s0].e1;;) {
            const std::int64_t t = next_unused(e);
            if (t < 0) break;
            used[std::size_t(t)] = 1;
            e = other(std::uint32_t(t), e);
            keys.push_back(e);
        }
        std::vector<std::uint64_t> back;
        for (std::uint64_t e = segs[s0].e0;;) {
            const std::int64_t t = next_unused(e);
            if (t < 0) break;
            used[std::size_t(t)] = 1;
            e = other(std::uint32_t(t), e);
            back.push_back(e);
        }
        keys.insert(keys.begin(), back.rbegin(), back.rend());
        std::vector<Eigen::Vector2d> pts;
        pts.reserve(keys.size());
        for (std::uint64_t k : keys) pts.push_back(where[k]);
        if (pts.size() >= 2) out.push_back(std::move(pts));
    }
    return out;
}

/// Douglas-Peucker simplification within `tol` (mm), keeping the ends.
std::vector<Eigen::Vector2d> simplify(const std::vector<Eigen::Vector2d>& p, double tol) {
    if (p.size() < 3) return p;
    std::vector<char> keep(p.size(), 0);
    keep.front() = keep.back() = 1;
    std::vector<std::pair<std::size_t, std::size_t>> stack{{0, p.size() - 1}};
    while (!stack.empty()) {
        const auto [a, b] = stack.back();
        stack.pop_back();
        if (b <= a + 1) continue;
        const Eigen::Vector2d d = p[b] - p[a];
        const double len = d.norm();
        double worst = -1;
        std::size_t at = a;
        for (std::size_t k = a + 1; k < b; ++k) {
            const Eigen::Vector2d q = p[k] - p[a];
            const double dist =
                len > 1e-12 ? std::abs(d.x() * q.y() - d.y() * q.x()) / len : q.norm();
            if (dist > worst) {
                worst = dist;
                at = k;
            }
        }
        if (worst > tol) {
            keep[at] = 1;
            stack.push_back({a, at});
            stack.push_back({at, b});
        }
    }
    std::vector<Eigen::Vector2d> out;
    for (std::size_t k = 0; k < p.size(); ++k)
        if (keep[k]) out.push_back(p[k]);
    return out;
}

// =============================================================================================
// [SECTION] Hatch
// =============================================================================================

/// A contour piece of a layer, in frame (a, b), marked in passes 1 ... passes.
struct ContourMark {
    std::vector<Eigen::Vector2d> points;
    int passes = 1;
};

/// A hatch piece: a straight segment a-b of a line (frame a, b), marked in passes first,
/// first + 2, ... last (one of the two interlaced sets). Pieces are a million per job: no heap.
struct HatchPiece {
    Eigen::Vector2d a, b;
    int first = 1, last = 1;
};

/// A run of touching hatch pieces on one line, in line order.
struct Stroke {
    int line = 0;
    double s0 = 0.0, s1 = 0.0;       ///< extent along the line
    std::vector<HatchPiece> pieces;  ///< in increasing s
    Eigen::Vector2d start() const { return pieces.front().a; }
    Eigen::Vector2d end() const { return pieces.back().b; }
};

/// A run of equal values on a hatch line, linked to its neighbours (absorb_short_runs merges).
struct ValueRun {
    int value;
    bool far;  ///< the design's floor is far below every sample of the run
    std::size_t start, len;
    int prev, next;
};

/// Replaces runs of equal value shorter than `min_run` samples by a neighbour's value that
/// differs by one pass: either neighbour where the design's floor is far (`far`: the next
/// layers correct a pass either way), only the lower one elsewhere (one pass less at most
/// leaves material, never removes design).
/// After a replacement the merged run is judged again (it may still be short). Linear: the runs
/// are a linked list (prev/next: indices, -1 and size() at the ends) that merges in O(1); what
/// stays linked from runs[0] is the line after absorption. The caller builds the runs from a
/// line's first non-zero sample to its last: the zeros beyond are no run's neighbour that
/// changes anything.
void absorb_short_runs(std::vector<ValueRun>& runs, int min_run) {
    const int m = int(runs.size());
    bool any_short = false;
    for (const ValueRun& run : runs) any_short |= run.value > 0 && int(run.len) < min_run;
    if (!any_short) return;
    const auto unlink = [&](int r) {
        if (runs[std::size_t(r)].prev >= 0)
            runs[std::size_t(runs[std::size_t(r)].prev)].next = runs[std::size_t(r)].next;
        if (runs[std::size_t(r)].next < m)
            runs[std::size_t(runs[std::size_t(r)].next)].prev = runs[std::size_t(r)].prev;
    };
    for (int r = 0; r < m;) {
        ValueRun& run = runs[std::size_t(r)];
        if (run.value > 0 && int(run.len) < min_run) {
            const int left = run.prev >= 0 ? runs[std::size_t(run.prev)].value : 0;
            const int right = run.next < m ? runs[std::size_t(run.next)].value : 0;
            const auto ok = [&](int to) {
                return to > 0 && (to == run.value - 1 || (run.far && to == run.value + 1));
            };
            int to = 0;
            if (ok(left)) to = left;
            if (ok(right) && (to == 0 || right < to)) to = right;
            if (to > 0) {
                run.value = to;
                if (run.prev >= 0 && runs[std::size_t(run.prev)].value == to) {
                    ValueRun& l = runs[std::size_t(run.prev)];
                    l.len += run.len;
                    l.far = l.far && run.far;
                    const int keep = run.prev;
                    unlink(r);
                    r = keep;
                }
                ValueRun& merged = runs[std::size_t(r)];
                if (merged.next < m && runs[std::size_t(merged.next)].value == to) {
                    const int q = merged.next;
                    merged.len += runs[std::size_t(q)].len;
                    merged.far = merged.far && runs[std::size_t(q)].far;
                    unlink(q);
                }
                continue;  // judge the merged run again
            }
        }
        r = run.next;
    }
}

// =============================================================================================
// [SECTION] Order
// =============================================================================================

/// Serpentine order of strokes: from the current point, the nearest stroke end; then, line by
/// line, the stroke on the adjacent line whose nearer end is closest (within `reach`), else
/// the globally nearest. Returns (stroke, reversed) in order.
std::vector<std::pair<int, bool>> order_strokes(const std::vector<Stroke>& strokes,
                                                const Eigen::Vector2d& from, double reach,
                                                double spacing) {
    std::vector<std::pair<int, bool>> order;
    if (strokes.empty()) return order;
    int lo = strokes.front().line, hi = lo;
    for (const Stroke& s : strokes) {
        lo = std::min(lo, s.line);
        hi = std::max(hi, s.line);
    }
    std::vector<std::vector<int>> by_line(std::size_t(hi - lo + 1));
    for (int k = 0; k < int(strokes.size()); ++k)
        by_line[std::size_t(strokes[k].line - lo)].push_back(k);
    std::vector<char> done(strokes.size(), 0);
    std::size_t left = strokes.size();
    Eigen::Vector2d at = from;
    int line = lo, dir = 1;
    bool have_line = false;
    while (left) {
        int pick = -1;
        bool rev = false;
        double best = std::numeric_limits<double>::infinity();
        const auto try_line = [&](int l) {
            if (l < lo || l > hi) return;
            for (int k : by_line[std::size_t(l - lo)]) {
                if (done[std::size_t(k)]) continue;
                const double ds = (strokes[std::size_t(k)].start() - at).squaredNorm();
                const double de = (strokes[std::size_t(k)].end() - at).squaredNorm();
                if (ds < best) {
                    best = ds;
                    pick = k;
                    rev = false;
                }
                if (de < best) {
                    best = de;
                    pick = k;
                    rev = true;
                }
            }
        };
        if (have_line) {
            try_line(line + dir);
            if (pick < 0 || best > reach * reach) {
                const int keep = pick;
                const bool keep_rev = rev;
                const double keep_best = best;
                pick = -1;
                best = std::numeric_limits<double>::infinity();
                try_line(line - dir);
                if (pick >= 0 && best <= reach * reach) {
                    dir = -dir;
                } else if (keep >= 0 && keep_best <= reach * reach) {
                    pick = keep;
                    rev = keep_rev;
                    best = keep_best;
                } else {
                    pick = -1;
                }
            }
        }
        if (pick < 0) {
            best = std::numeric_limits<double>::infinity();
            if (!have_line) {
                for (int k = 0; k < int(strokes.size()); ++k) {
                    if (done[std::size_t(k)]) continue;
                    const double ds = (strokes[std::size_t(k)].start() - at).squaredNorm();
                    const double de = (strokes[std::size_t(k)].end() - at).squaredNorm();
                    if (ds < best) {
                        best = ds;
                        pick = k;
                        rev = false;
                    }
                    if (de < best) {
                        best = de;
                        pick = k;
                        rev = true;
                    }
                }
            } else {
                // The nearest unvisited stroke end, searching lines outwards from the current
                // one: a line d away is at least d·spacing away.
                for (int d = 0;; ++d) {
                    if (line - d < lo && line + d > hi) break;
                    if (pick >= 0 && (d * spacing) * (d * spacing) > best) break;
                    try_line(line - d);
                    if (d > 0) try_line(line + d);
                }
            }
        }
        done[std::size_t(pick)] = 1;
        --left;
        order.push_back({pick, rev});
        at = rev ? strokes[std::size_t(pick)].start() : strokes[std::size_t(pick)].end();
        line = strokes[std::size_t(pick)].line;
        have_line = true;
    }
    return order;
}

/// A contour as a path polyline in the focal plane at height h.
PathPolyline contour_polyline(const ContourMark& m, const BeamFrame& frame, double h) {
    PathPolyline pl;
    pl.contour = true;
    pl.last_pass = m.passes;
    pl.points.reserve(m.points.size());
    for (const auto& p : m.points) pl.points.push_back(frame.to_world(p.x(), p.y(), h));
    return pl;
}

/// A hatch piece as a path polyline in the focal plane at height h, run from b to a if reversed.
PathPolyline hatch_polyline(const HatchPiece& m, bool reversed, const BeamFrame& frame, double h) {
    PathPolyline pl;
    pl.first_pass = m.first;
    pl.last_pass = m.last;
    // A range of one pass has no stride: an interlaced set cut down to one pass kept step 2
    // in layers of one pass, which validate_path (and so `crownprep ablate`) refused.
    pl.pass_step = m.last > m.first ? 2 : 1;
    const Eigen::Vector2d& p = reversed ? m.b : m.a;
    const Eigen::Vector2d& q = reversed ? m.a : m.b;
    pl.points = {frame.to_world(p.x(), p.y(), h), frame.to_world(q.x(), q.y(), h)};
    return pl;
}

}  // namespace

// =============================================================================================
// [SECTION] LaserPlanner::plan
// =============================================================================================

Result<LaserPath> LaserPlanner::plan(const LaserParameters& laser, Report* report,
                                     const Progress& progress) const {
    if (auto ok = validate(laser); !ok) return ok.error();
    const Impl& im = *impl_;
    const MaterialModel& material = im.options.material;
    const TrackProfile pe = track_profile(laser, material.enamel);
    const TrackProfile pd = track_profile(laser, material.dentine);
    for (const auto& [name, prof, tis] :
         {std::tuple{"enamel", pe, material.enamel}, std::tuple{"dentine", pd, material.dentine}})
        if (!(prof.pass_depth_mm > 0)) {
            std::ostringstream msg;
            msg << "laser planner: the peak fluence " << peak_fluence_j_cm2(laser)
                << " J/cm² does not exceed the " << name << " ablation threshold "
                << tis.threshold_fluence_j_cm2
                << " J/cm²: raise average_power_w or shrink the spot";
            return Error{ErrorCode::InvalidInput, msg.str()};
        }
    const ColumnGrid& g = im.columns.grid;
    const double spacing = line_spacing_mm(laser);
    if (spacing < 0.5 * g.pitch) {
        // Said in the laser's terms, what a slider or a flag changes (an API caller can also
        // create the planner with grid_mm <= 2 x spacing, see the header).
        const double max_overlap = 1.0 - 0.5 * g.pitch / laser.spot_diameter_mm;
        std::ostringstream msg;
        msg.precision(3);
        msg << "laser planner: a " << laser.spot_diameter_mm * 1000 << " um spot at "
            << laser.overlap << " overlap puts the hatch lines " << spacing * 1000
            << " um apart, closer than the " << 0.5 * g.pitch * 1000
            << " um the planner resolves (half its " << g.pitch * 1000 << " um column pitch): ";
        if (max_overlap > 0)
            msg << "use an overlap of at most " << std::floor(max_overlap * 100 + 1e-9) / 100
                << " or a wider spot";
        else
            msg << "use a wider spot";
        return Error{ErrorCode::InvalidInput, msg.str()};
    }
    const int threads = laser_detail::worker_count(im.options.threads);
    const double step = laser.layer_step_mm;
    const double clearance = std::max(pe.radius_mm, pd.radius_mm);
    const double de = pe.pass_depth_mm, dd = pd.pass_depth_mm;
    const double sample = 0.5 * std::min(g.pitch, spacing);
    const std::size_t n = g.size();

    MaterialColumns cols = im.columns;  // the surface model this plan lowers
    const std::vector<float>& floor = im.floor;
    LayerFields f;
    f.need.assign(n, 0.0f);
    f.allow.assign(n, std::numeric_limits<float>::infinity());
    f.need_capped.assign(n, 0.0f);
    f.last.assign(n, 0);
    f.dist.assign(n, 0.0f);
    f.dist_low.assign(n, 0.0f);
    f.finished.assign(n, 0);
    f.top_enamel.assign(n, 0);
    f.stale.assign(n, 1);
    f.row_marked.assign(n, 0);
    f.hatch_count.assign(n, 0);
    f.hatch_base.assign(n, 0);
    f.hatch_ring.assign(n, 0);
    f.code.assign(n, 0);
    f.near_d.assign(n, 0.0);
    f.near_t.assign(n, 0);
    DoseField dose;
    dose.reset(n);

    // Layers start at the highest material the job removes and end at the lowest floor.
    double h_top = -std::numeric_limits<double>::infinity(),
           h_low = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < n; ++c) {
        if (cols.empty(c)) continue;
        const double fl = floor[c];
        if (cols.passes_to(c, fl, de, dd) < 0.5) continue;
        h_top = std::max(h_top, double(cols.top(c)));
        double bottom = fl;
        if (!(fl > kNoFloor)) bottom = cols.segments[cols.offset[c + 1] - 1].bottom;
        h_low = std::min(h_low, bottom);
    }
    LaserPath path;
    path.laser = laser;
    path.material = material;
    path.direction = im.beam;
    path.volume_mm3 = im.removal_mm3;
    path.unreachable_mm3 = im.unreachable_mm3;
    if (!std::isfinite(h_top)) {
        path.totals = summarize_path(path);
        return path;
    }
    const int max_layers = int(std::ceil((h_top - h_low) / step)) + 1;
    // The hatch's dose model (step 4 of a layer) weighs the lines within the groove's radius kr
    // (in line spacings) of a column by (kr² - y²)^{3/2}, normalised over the lattice: the
    // weights depend only on the column's fractional position across the lines, so they are
    // tabulated once (offsets d_lo..d_hi from the line below, linear between kWeightBins bins;
    // error ~1e-7 of a pass).
    const double kr = clearance / spacing;
    const double kr2 = kr * kr;
    const int d_lo = int(std::floor(-kr)), d_hi = int(std::ceil(1 + kr));
    const int n_offsets = d_hi - d_lo + 1;
    std::vector<double> weight_table(std::size_t(kWeightBins + 1) * std::size_t(n_offsets), 0.0);
    for (int b = 0; b <= kWeightBins; ++b) {
        const double fr = double(b) / kWeightBins;
        double* w = &weight_table[std::size_t(b) * std::size_t(n_offsets)];
        double norm = 0.0;
        for (int d = 0; d < n_offsets; ++d) {
            const double y = fr - (d_lo + d), t = kr2 - y * y;
            w[d] = t > 0 ? t * std::sqrt(t) : 0.0;
            norm += w[d];
        }
        for (int d = 0; d < n_offsets; ++d) w[d] = norm > 0 ? w[d] / norm : 0.0;
    }
    // Per bin, the offsets whose weight at either end of the bin is non-zero (the groove
    // reaches 2-3 of the 6 lines).
    std::vector<std::pair<int, int>> weight_span(std::size_t(kWeightBins), {0, 0});
    for (int b = 0; b < kWeightBins; ++b) {
        const double* w0 = &weight_table[std::size_t(b) * std::size_t(n_offsets)];
        const double* w1 = w0 + n_offsets;
        int lo = n_offsets, hi = 0;
        for (int d = 0; d < n_offsets; ++d)
            if (w0[d] > 0 || w1[d] > 0) {
                lo = std::min(lo, d);
                hi = d + 1;
            }
        weight_span[std::size_t(b)] = {lo, std::max(lo, hi)};
    }
    const int radius_cells = int(std::ceil((clearance + 2 * g.pitch) / g.pitch));
    const double far = clearance + 3 * g.pitch;
    // Distance from a finished column's edge to the columns around it, (di, dj) row-major.
    std::vector<double> stamp;
    for (int dj = -radius_cells; dj <= radius_cells; ++dj)
        for (int di = -radius_cells; di <= radius_cells; ++di)
            stamp.push_back(g.pitch * std::sqrt(double(di * di + dj * dj)) - 0.5 * g.pitch);
    // Blocks with a column not yet finished (the surface only goes down, so a block once all
    // finished or air stays so), blocks of this layer's need, and of the last layer's hatch
    // fields (cleared before the next layer writes its own).
    BlockMask live, need_mask, prev_work;
    live.reset(g, 1);
    need_mask.reset(g, 0);
    prev_work.reset(g, 0);
    const Rect all{0, g.na - 1, 0, g.nb - 1};
    std::vector<double> along_i, across_i, along_j, across_j;  // the hatch dose's scratch
    for (int l = 0; l < max_layers; ++l) {
        if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
        progress.report(std::min(1.0, double(l) / max_layers), "planning layers");
        const double slab_top = h_top - std::min(l, max_layers - 1) * step;
        const double slab_bottom = slab_top - step;
        // Fields: need (passes to max(floor, slab bottom)), finished columns.
        std::vector<Rect> rects(static_cast<std::size_t>(threads));
        std::fill(need_mask.on.begin(), need_mask.on.end(), std::uint8_t(0));
        for_each_block(
            live, all, threads,
            [&](int bi, int bj, int ia, int ib, int ja, int jb, std::size_t chunk) {
                Rect r;
                bool any_live = false, any_need = false;
                for (int j = ja; j <= jb; ++j)
                    for (int i = ia; i <= ib; ++i) {
                        const std::size_t c = g.index(i, j);
                        f.need[c] = 0.0f;
                        // Finished stays finished (the surface only goes down); air stays air.
                        if (f.finished[c]) continue;
                        if (cols.empty(c)) {
                            f.allow[c] = std::numeric_limits<float>::infinity();
                            continue;
                        }
                        const double fl = floor[c];
                        // Untouched since its last count and still below the slab: nothing to
                        // do here this layer, and its passes to the floor are as counted.
                        if (!f.stale[c] && double(cols.top(c)) <= slab_bottom) {
                            f.last[c] = fl >= slab_bottom ? 1 : 0;
                            any_live = true;
                            continue;
                        }
                        f.stale[c] = 0;
                        const double to_floor = cols.passes_to(c, fl, de, dd);
                        if (to_floor < 0.5) {
                            f.finished[c] = 1;
                            // Only a design below needs protecting: a column that ran out of
                            // material (the last skin of a bulge's underside, no design under
                            // it) must not cap its neighbours, or the skin next to it stays.
                            f.allow[c] = fl > -1e30 ? float(to_floor)
                                                    : std::numeric_limits<float>::infinity();
                            continue;
                        }
                        // What a neighbour's groove may add here before it cuts the design
                        // (unbounded where no design lies below: running out of material there
                        // cuts nothing).
                        f.allow[c] =
                            fl > -1e30 ? float(to_floor) : std::numeric_limits<float>::infinity();
                        f.last[c] = fl >= slab_bottom ? 1 : 0;  // the floor lies in this slab
                        f.top_enamel[c] =
                            cols.segments[cols.cursor[c]].tissue == Tissue::Enamel ? 1 : 0;
                        double need =
                            fl >= slab_bottom ? to_floor : cols.passes_to(c, slab_bottom, de, dd);
                        // A column whose target is its floor and that is within a pass of it is
                        // left alone: the previous layer's rounding put it there, and firing the
                        // noise would scatter one-pass pieces over the whole floor.
                        if (fl >= slab_bottom && need < 1.0) need = 0.0;
                        // A skin of less than half a pass with no design near below it (the
                        // last of a bulge's underside) gets a pass: left alone it would stay.
                        if (need > 1e-3 && need < 0.5 && fl < slab_bottom - 2 * step) need = 1.0;
                        f.need[c] = float(need);
                        any_live = true;
                        if (need >= 0.5) {
                            r.add(i, j);
                            any_need = true;
                        }
                    }
                rects[chunk].add(r);
                if (!any_live) live.on[live.block(bi, bj)] = 0;
                need_mask.on[need_mask.block(bi, bj)] = any_need ? 1 : 0;
            });
        Rect act;
        for (const Rect& r : rects) act.add(r);
        // Where the floor is still two layers or more below, the need is smoothed over the
        // groove's width (1-2-1 in each direction): the beam cannot put different depths into
        // neighbouring columns, and chasing column-scale roughness (a layer crossing from enamel
        // into dentine, which goes twice as fast, leaves some) makes the model's columns follow
        // commands that real ones, anywhere between them, do not.
        // Then a groove reaches the columns within its radius, so a column gets no more passes
        // than any neighbour within the radius can take before its floor (the dose there is an
        // average of the counts around it). Else the blur of a steep need digs into the floor:
        // at the foot of a wall, or where a layer crosses from enamel (4 um a pass) into dentine
        // (9 um a pass) and neighbouring columns need twice the passes of each other.
        // (The smoothing keeps a need >= 0.5 at >= 0.5 and the cap reads only `allow`, which it
        // does not change: one pass applies both.)
        if (!act.empty()) {
            for_each_flagged(need_mask, act, threads, [&](int i, int j) {
                const std::size_t c = g.index(i, j);
                f.need_capped[c] = f.need[c];
                if (!(f.need[c] >= 0.5f) || !(double(floor[c]) < slab_bottom - 2 * step)) return;
                double sum = 0.0, wsum = 0.0;
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di) {
                        const int ni = i + di, nj = j + dj;
                        if (ni < 0 || nj < 0 || ni >= g.na || nj >= g.nb) continue;
                        const std::size_t nc = g.index(ni, nj);
                        if (!(f.need[nc] >= 0.5f)) continue;  // only among columns to be cut
                        const double w8 = (di ? 1.0 : 2.0) * (dj ? 1.0 : 2.0);
                        sum += w8 * f.need[nc];
                        wsum += w8;
                    }
                f.need_capped[c] = float(sum / wsum);
            });
            std::vector<std::pair<int, int>> disk;
            const int rc = int(std::ceil(clearance / g.pitch));
            for (int dj = -rc; dj <= rc; ++dj)
                for (int di = -rc; di <= rc; ++di)
                    if ((di || dj) && g.pitch * std::sqrt(double(di * di + dj * dj)) <= clearance)
                        disk.push_back({di, dj});
            for_each_flagged(need_mask, act, threads, [&](int i, int j) {
                const std::size_t c = g.index(i, j);
                float lim = f.need_capped[c];
                if (lim >= 0.5f)
                    for (const auto& [di, dj] : disk) {
                        const int ni = i + di, nj = j + dj;
                        if (ni < 0 || nj < 0 || ni >= g.na || nj >= g.nb) continue;
                        lim = std::min(lim, f.allow[g.index(ni, nj)]);
                    }
                f.need[c] = lim;
            });
        }
        if (act.empty()) {
            continue;
        }
        // Clearance: distance to the nearest finished column, stamped from the boundary of the
        // finished set within reach of the active rectangle. Finished columns standing above
        // the slab are walls (dist): nothing is marked within the clearance of them, and their
        // offset is the contour. Finished columns at the slab's level are floor (dist_low):
        // near them at most one pass, so a column that finished a pass early does not punch a
        // hole into its neighbours' hatch.
        Rect ext{
            std::max(0, act.i0 - radius_cells - 1), std::min(g.na - 1, act.i1 + radius_cells + 1),
            std::max(0, act.j0 - radius_cells - 1), std::min(g.nb - 1, act.j1 + radius_cells + 1)};
        // The fields are read within four columns of a column with need (work), and a column's
        // value comes from finished columns within radius_cells (<= kBlock) of it (src).
        const BlockMask work = need_mask.dilated();
        const BlockMask src = work.dilated();
        for_each_flagged(work, ext, threads, [&](int i, int j) {
            f.dist[g.index(i, j)] = f.dist_low[g.index(i, j)] = float(far);
        });
        // Steeper than 2:1 (63°), or at the design's edge.
        const auto steep_floor = [&](int i, int j) {
            const auto fl = [&](int a, int b) -> double {
                if (a < 0 || b < 0 || a >= g.na || b >= g.nb)
                    return -std::numeric_limits<double>::infinity();
                return floor[g.index(a, b)];
            };
            const double c0 = fl(i, j),
                         gx = std::max(std::abs(fl(i + 1, j) - c0), std::abs(fl(i - 1, j) - c0)),
                         gy = std::max(std::abs(fl(i, j + 1) - c0), std::abs(fl(i, j - 1) - c0));
            return !(std::max(gx, gy) <= 2.0 * g.pitch);
        };
        for_each_flagged_spilling(
            src, ext, radius_cells <= kBlock ? threads : 1, [&](int i, int j) {
                const std::size_t c = g.index(i, j);
                if (!f.finished[c]) return;
                const bool wall = cols.top(c) > slab_top + step;
                // A finished column at or below the slab caps its neighbours at one pass when
                // its surface is flat enough for a groove's flank to cut into it; on a steep
                // design surface (the root's flank under a bulge) the flank's vertical bite is a
                // small normal one, and the material above must go.
                if (!wall && steep_floor(i, j)) return;
                std::vector<float>& field = wall ? f.dist : f.dist_low;
                const bool edge = (i > 0 && !f.finished[c - 1]) ||
                                  (i + 1 < g.na && !f.finished[c + 1]) ||
                                  (j > 0 && !f.finished[c - std::size_t(g.na)]) ||
                                  (j + 1 < g.nb && !f.finished[c + std::size_t(g.na)]);
                if (!edge) {
                    field[c] = std::min(field[c], float(-0.5 * g.pitch));
                    return;
                }
                for (int dj = -radius_cells; dj <= radius_cells; ++dj) {
                    const int jj = j + dj;
                    if (jj < ext.j0 || jj > ext.j1) continue;
                    const double* d_row =
                        &stamp[std::size_t(dj + radius_cells) * std::size_t(2 * radius_cells + 1)];
                    for (int di = -radius_cells; di <= radius_cells; ++di) {
                        const int ii = i + di;
                        if (ii < ext.i0 || ii > ext.i1) continue;
                        const double d = d_row[di + radius_cells];
                        float& slot = field[g.index(ii, jj)];
                        if (d < slot) slot = float(d);
                    }
                }
            });
        const auto in_grid = [&](int i, int j) { return i >= 0 && j >= 0 && i < g.na && j < g.nb; };
        const auto need_at = [&](int i, int j) {
            return in_grid(i, j) ? double(f.need[g.index(i, j)]) : 0.0;
        };
        const auto dist_at = [&](int i, int j) {
            return in_grid(i, j) ? double(f.dist[g.index(i, j)]) : far;
        };

        const double h_focus = slab_top - 0.5 * step;
        // (1) Contours along finished design surfaces, offset by the clearance.
        std::vector<ContourMark> contour_marks;
        {
            Rect r = act;
            r.i0 = std::max(0, r.i0 - 1);
            r.j0 = std::max(0, r.j0 - 1);
            r.i1 = std::min(g.na - 1, r.i1 + 1);
            r.j1 = std::min(g.nb - 1, r.j1 + 1);
            auto lines = iso_lines(
                g, r, [&](int i, int j) { return dist_at(i, j) - clearance; },
                [&](int i, int j) { return need_at(i, j) >= 1.5; }, need_mask);
            for (auto& line : lines) {
                line = simplify(line, 0.05 * g.pitch);
                // Pass count per vertex: the need of the nearest fireable column (outside the
                // clearance) among the corners of its cell, rounded.
                std::vector<int> count(line.size());
                for (std::size_t k = 0; k < line.size(); ++k) {
                    const double x = (line[k].x() - g.a0) / g.pitch,
                                 y = (line[k].y() - g.b0) / g.pitch;
                    const int i = int(std::floor(x)), j = int(std::floor(y));
                    // The least need among the fireable columns around the vertex: the
                    // contour's groove covers them all, so more would over-cut the least needy
                    // (a lagging column in the clearance band must not set the count).
                    double value = std::numeric_limits<double>::infinity(), low = far;
                    for (int q = -1; q <= 2; ++q)
                        for (int r2 = -1; r2 <= 2; ++r2) {
                            const int ii = i + q, jj = j + r2;
                            if (!in_grid(ii, jj)) continue;
                            low = std::min(low, double(f.dist_low[g.index(ii, jj)]));
                            if (dist_at(ii, jj) < clearance || need_at(ii, jj) < 0.5) continue;
                            value = std::min(value, need_at(ii, jj));
                        }
                    if (!std::isfinite(value)) value = 0.0;
                    count[k] = int(std::lround(value));
                    // Next to columns that already reached the floor (the foot of the wall in
                    // the last layers) at most one pass, like the hatch: the contour's flank
                    // reaches them.
                    if (low < clearance) count[k] = std::min(count[k], 1);
                }
                // Split into pieces of constant count (a segment takes its start's count).
                std::size_t a = 0;
                while (a + 1 < line.size()) {
                    std::size_t b = a + 1;
                    while (b + 1 < line.size() && count[b] == count[a]) ++b;
                    if (count[a] > 0) {
                        ContourMark m;
                        m.passes = count[a];
                        m.points.assign(line.begin() + std::ptrdiff_t(a),
                                        line.begin() + std::ptrdiff_t(b) + 1);
                        contour_marks.push_back(std::move(m));
                    }
                    a = b;
                }
            }
        }
        // The contour's dose, then the hatch needs what remains.
        std::vector<Track> tracks;
        for (const ContourMark& m : contour_marks)
            for (std::size_t k = 0; k + 1 < m.points.size(); ++k)
                tracks.push_back({m.points[k], m.points[k + 1], double(m.passes)});
        // The planner's surface model removes exactly what the simulator will: the grooves of
        // the log law in each tissue (any simpler model drifts away from it where the counts
        // vary from column to column, at walls and where a layer crosses into dentine).
        if (!tracks.empty())
            laser_detail::rasterize_tracks_parallel(g, tracks, pe, pd, dose, threads);
        // Hatch counts over the active rectangle and a margin of two columns (read by the
        // hatch lines' samples), then one column of overscan: a column with nothing to remove
        // in this layer next to one that has gets its neighbour's count when it is air or far
        // from its floor, so the edge of the material gets the full dose of both neighbouring
        // lines (the overscan stays within half a spot of the material).
        const Rect hr{std::max(0, act.i0 - 2), std::min(g.na - 1, act.i1 + 2),
                      std::max(0, act.j0 - 2), std::min(g.nb - 1, act.j1 + 2)};
        // Counts are non-zero only within two columns of a column with need (work); what the
        // last layer wrote is cleared first, so outside work every count and code is zero.
        for_each_flagged(prev_work, all, threads, [&](int i, int j) {
            const std::size_t c = g.index(i, j);
            f.hatch_base[c] = f.hatch_ring[c] = f.hatch_count[c] = 0;
            f.code[c] = 0;
        });
        prev_work = work;
        for_each_flagged(work, hr, threads, [&](int i, int j) {
            const std::size_t c = g.index(i, j);
            int cnt = 0;
            if (f.need[c] >= 0.5f && f.dist[c] >= clearance) {
                // Passes the contour already gives, in the tissue on top.
                // (need > 0: its top tissue was read this layer.)
                const bool enamel_top = f.top_enamel[c] != 0;
                const double done = enamel_top ? dose.enamel[c] / de : dose.dentine[c] / dd;
                const double want = std::max(0.0, double(f.need[c]) - done);
                // In a column's last layer round with a bias to less: the groove's
                // blur is not in the model, and what stays is better than what is cut.
                cnt = f.last[c] ? int(std::floor(want)) : int(std::lround(want));
                if (f.dist_low[c] < clearance) cnt = std::min(cnt, 1);
            }
            f.hatch_base[c] = cnt;
        });
        // Two rings of overscan (marks are kept within half a spot of the material below).
        const auto dilate = [&](const std::vector<std::int32_t>& from,
                                std::vector<std::int32_t>& to) {
            for_each_flagged(work, hr, threads, [&](int i, int j) {
                const std::size_t c = g.index(i, j);
                int cnt = from[c];
                if (cnt == 0 && !f.finished[c] && f.dist[c] >= clearance &&
                    f.dist_low[c] >= clearance && f.need[c] < 0.5f) {
                    int nb = 0;
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) {
                            const int ni = i + di, nj = j + dj;
                            if ((di || dj) && ni >= hr.i0 && ni <= hr.i1 && nj >= hr.j0 &&
                                nj <= hr.j1)
                                nb = std::max(nb, from[g.index(ni, nj)]);
                        }
                    if (nb > 0 &&
                        (cols.empty(c) || cols.passes_to(c, floor[c], de, dd) >= 2.0 * nb))
                        cnt = nb;
                }
                to[c] = cnt;
            });
        };
        dilate(f.hatch_base, f.hatch_ring);
        dilate(f.hatch_ring, f.hatch_count);
        // Blocks with a hatch count (the hatch samples skip the others).
        BlockMask hatch_mask;
        hatch_mask.reset(g, 0);
        for_each_block(
            work, hr, threads, [&](int bi, int bj, int ia, int ib, int ja, int jb, std::size_t) {
                bool any = false;
                for (int j = ja; j <= jb; ++j)
                    for (int i = ia; i <= ib; ++i) {
                        const std::size_t c = g.index(i, j);
                        const int cnt = f.hatch_count[c];
                        // The hatch samples read one compact code: count, overscan,
                        // floor far.
                        std::uint16_t code = std::uint16_t(std::min(cnt, int(kCodeCount)));
                        if (cnt > 0 && f.hatch_base[c] == 0) code |= kCodeOverscan;
                        if (double(floor[c]) < slab_bottom - 2 * step) code |= kCodeFar;
                        f.code[c] = code;
                        any |= cnt > 0;
                    }
                hatch_mask.on[hatch_mask.block(bi, bj)] = any ? 1 : 0;
            });
        // (2) Hatch lines at this layer's angle over the active rectangle.
        const double theta = std::fmod(l * laser.hatch_rotation_rad, std::numbers::pi);
        const Eigen::Vector2d dir(std::cos(theta), std::sin(theta)),
            nrm(-std::sin(theta), std::cos(theta));
        const Eigen::Vector2d o(g.a0 + 0.5 * (g.na - 1) * g.pitch,
                                g.b0 + 0.5 * (g.nb - 1) * g.pitch);
        double on_lo = std::numeric_limits<double>::infinity(), on_hi = -on_lo, os_lo = on_lo,
               os_hi = -on_lo;
        for (int ci = 0; ci < 4; ++ci) {
            const Eigen::Vector2d corner(
                g.a(ci & 1 ? act.i1 : act.i0) + (ci & 1 ? 1 : -1) * g.pitch,
                g.b(ci & 2 ? act.j1 : act.j0) + (ci & 2 ? 1 : -1) * g.pitch);
            const double pn = (corner - o).dot(nrm), ps = (corner - o).dot(dir);
            on_lo = std::min(on_lo, pn);
            on_hi = std::max(on_hi, pn);
            os_lo = std::min(os_lo, ps);
            os_hi = std::max(os_hi, ps);
        }
        const double half_spot = 0.5 * laser.spot_diameter_mm;
        const double inv_pitch = 1.0 / g.pitch;
        // Overscan: a mark beyond the slab's material stays within half a spot of the tooth.
        // The distance from the column's centre (d_c, cached per overscan column with its
        // nearest triangle) bounds it for a sample p: d_c - |p - c| <= d(p) <= min(d_c + |p - c|,
        // d(p, nearest triangle of c)); only where the bounds straddle half a spot is the BVH
        // asked again, so the answer is the exact query's.
        // A sample maps to its nearest column, so |p - c| < pitch: a column farther than
        // half_spot + pitch from the tooth fails every sample's test, exactly as it would with its
        // distance (the BVH search stops at that radius).
        const double near_reach = (half_spot + g.pitch) * (1 + 1e-9);
        for_each_flagged(hatch_mask, hr, threads, [&](int i, int j) {
            const std::size_t c = g.index(i, j);
            if (!(f.code[c] & kCodeOverscan)) return;
            const auto cp = im.original_bvh->closest_point_within(
                im.frame.to_world(g.a(i), g.b(j), h_focus), near_reach);
            f.near_d[c] = cp ? cp->distance : std::numeric_limits<double>::infinity();
            f.near_t[c] = cp ? cp->triangle : 0;
        });
        const auto overscan_ok = [&](const Eigen::Vector2d& p, int i, int j) {
            const std::size_t c = g.index(i, j);
            const double dc = f.near_d[c];
            if (!std::isfinite(dc)) return false;
            const double dpc = (p - Eigen::Vector2d(g.a(i), g.b(j))).norm();
            if (dc - dpc > half_spot) return false;
            if (dc + dpc <= half_spot) return true;
            const Eigen::Vector3d P = im.frame.to_world(p.x(), p.y(), h_focus);
            const auto& t = im.original.triangles[f.near_t[c]];
            Eigen::Vector3d bary;
            if ((closest_point_on_triangle(P, im.original.positions[t[0]],
                                           im.original.positions[t[1]], im.original.positions[t[2]],
                                           bary) -
                 P)
                    .norm() <= half_spot)
                return true;
            // (The margin keeps a point at exactly half a spot, whatever sqrt's rounding.)
            const auto cp = im.original_bvh->closest_point_within(P, half_spot * (1 + 1e-9));
            return cp && cp->distance <= half_spot;
        };
        // The rectangle the counts cover, for clipping the lines.
        const double ra0 = g.a(hr.i0) - 0.5 * g.pitch, ra1 = g.a(hr.i1) + 0.5 * g.pitch;
        const double rb0 = g.b(hr.j0) - 0.5 * g.pitch, rb1 = g.b(hr.j1) + 0.5 * g.pitch;
        // Interlaced hatch: set A (odd passes) on lines at (k + 1/2)·h, set B (even passes) at
        // k·h. A column needing n passes gets ceil(n/2) from A and floor(n/2) from B.
        const int min_run = std::max(2, int(std::ceil(0.3 / sample)));
        // Per hatch line, its sampled values (passes of its set) after absorption: the planner's
        // dose model reads them back (a tent across the lines, linear along them).
        // The samples of a line are its non-zero span [m0, m0 + size), at `begin` in its set's
        // `values` (one buffer per set: the read-back walks neighbouring lines together).
        struct LineSamples {
            int m0 = 0;
            std::uint32_t begin = 0, size = 0;
        };
        struct LineSet {
            double phase = 0.0;
            int k_lo = 0;
            std::vector<LineSamples> lines;
            // Passes of one set: at most (kCodeCount + 1) / 2, so 16 bits (half the read-back's
            // memory traffic of int).
            std::vector<std::uint16_t> values;
        };
        LineSet set_a, set_b;
        const auto build_strokes = [&](double phase, bool odd) {
            std::vector<Stroke> strokes;
            std::vector<ValueRun> runs;
            const int k_lo = int(std::floor(on_lo / spacing - phase)) - 1;
            const int k_hi = int(std::ceil(on_hi / spacing - phase)) + 1;
            LineSet& set = odd ? set_a : set_b;
            set.phase = phase;
            set.k_lo = k_lo;
            set.lines.assign(std::size_t(k_hi - k_lo + 1), LineSamples{});
            set.values.clear();
            const auto value_of = [&](int cnt) { return odd ? (cnt + 1) / 2 : cnt / 2; };
            for (int k = k_lo; k <= k_hi; ++k) {
                const Eigen::Vector2d base = o + ((k + phase) * spacing) * nrm;
                // Clip the line base + s·dir to the rectangle (slab method).
                double s_lo = os_lo, s_hi = os_hi;
                for (int ax = 0; ax < 2; ++ax) {
                    const double lo = ax ? rb0 : ra0, hi = ax ? rb1 : ra1;
                    if (std::abs(dir[ax]) < 1e-12) {
                        if (base[ax] < lo || base[ax] > hi) s_hi = s_lo - 1;
                        continue;
                    }
                    double t0 = (lo - base[ax]) / dir[ax], t1 = (hi - base[ax]) / dir[ax];
                    if (t0 > t1) std::swap(t0, t1);
                    s_lo = std::max(s_lo, t0);
                    s_hi = std::min(s_hi, t1);
                }
                if (!(s_hi > s_lo)) continue;
                const int m0 = int(std::floor((s_lo - os_lo) / sample));
                const int m1 = int(std::ceil((s_hi - os_lo) / sample));
                const int count = m1 - m0 + 1;
                const auto piece = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, int v) {
                    return HatchPiece{a, b, odd ? 1 : 2, odd ? 2 * v - 1 : 2 * v};
                };
                // Values along the line, as runs of equal value from the first non-zero sample
                // to the last; short runs that differ by one pass from a neighbour are absorbed
                // where the design's floor is still two layers away (the next layers correct a
                // pass either way), so noise does not cut the line to pieces.
                runs.clear();
                int open_value = -1;  // the run being sampled (-1: before the first non-zero)
                std::size_t open_start = 0;
                bool open_far = true;
                const auto sampled = [&](int q, int v, bool floor_far) {
                    if (v == open_value) {
                        open_far = open_far && floor_far;
                        return;
                    }
                    if (open_value >= 0) {
                        const int r = int(runs.size());
                        runs.push_back({open_value, open_far, open_start,
                                        std::size_t(q) - open_start, r - 1, r + 1});
                    } else if (v == 0) {
                        return;  // leading zeros
                    }
                    open_value = v;
                    open_start = std::size_t(q);
                    open_far = floor_far;
                };
                const Eigen::Vector2d p0 = base + (os_lo + m0 * sample) * dir;
                const Eigen::Vector2d step_vec = sample * dir;
                const double px0 = p0.x(), py0 = p0.y(), sx = step_vec.x(), sy = step_vec.y();
                // Samples from (px, py) on that stay inside the block of columns [c0, c0 +
                // kBlock) x [d0, d0 + kBlock) (the current one included): a block without counts
                // is skipped whole (its samples would all read zero).
                const auto run_in_block = [&](double px, double py, int c0, int d0) {
                    const double p[2] = {px, py}, sv[2] = {sx, sy}, origin[2] = {g.a0, g.b0};
                    const int first[2] = {c0, d0};
                    double t = std::numeric_limits<double>::infinity();
                    for (int ax = 0; ax < 2; ++ax) {
                        if (std::abs(sv[ax]) < 1e-15) continue;
                        const double lo = origin[ax] + (first[ax] - 0.5) * g.pitch;
                        t = std::min(t,
                                     ((sv[ax] > 0 ? lo + kBlock * g.pitch : lo) - p[ax]) / sv[ax]);
                    }
                    return std::max(1, int(std::min(std::floor(t), double(count))));
                };
                for (int q = 0; q < count;) {
                    // The sample's nearest column; fast rounding (coordinates > -1e4 cells).
                    const double px = px0 + double(q) * sx, py = py0 + double(q) * sy;
                    const int i = int((px - g.a0) * inv_pitch + 16384.5) - 16384;
                    const int j = int((py - g.b0) * inv_pitch + 16384.5) - 16384;
                    if (i < hr.i0 || i > hr.i1 || j < hr.j0 || j > hr.j1) {
                        sampled(q, 0, true);
                        ++q;
                        continue;
                    }
                    // i, j >= 0 here: the block by shifts.
                    const int bi = int(unsigned(i) / unsigned(kBlock)),
                              bj = int(unsigned(j) / unsigned(kBlock));
                    if (!hatch_mask.on[hatch_mask.block(bi, bj)]) {
                        sampled(q, 0, true);
                        q += run_in_block(px, py, bi * kBlock, bj * kBlock);
                        continue;
                    }
                    const std::uint16_t code = f.code[g.index(i, j)];
                    const int cnt = code & kCodeCount;
                    int v = 0;
                    if (cnt &&
                        (!(code & kCodeOverscan) || overscan_ok(Eigen::Vector2d(px, py), i, j)))
                        v = value_of(cnt);
                    sampled(q, v, (code & kCodeFar) != 0);
                    ++q;
                }
                sampled(count, 0, true);  // closes the last non-zero run
                while (!runs.empty() && runs.back().value == 0) runs.pop_back();
                if (runs.empty()) continue;
                absorb_short_runs(runs, min_run);
                // The line's samples for the dose read-back, then its pieces: one per run, a
                // value change at the middle between two samples, a stroke per run of non-zero
                // runs from its first sample to its last.
                const std::size_t q_first = runs.front().start;
                std::size_t q_end = q_first;
                LineSamples& samples = set.lines[std::size_t(k - k_lo)];
                samples.m0 = m0 + int(q_first);
                samples.begin = std::uint32_t(set.values.size());
                const auto sv_of = [&](std::size_t q) { return os_lo + (m0 + int(q)) * sample; };
                Stroke cur;
                int prev = 0;
                const auto close = [&]() {
                    cur.pieces.back().b = base + sv_of(q_end - 1) * dir;
                    std::erase_if(cur.pieces, [](const HatchPiece& m) {
                        return !((m.b - m.a).squaredNorm() > 1e-14);
                    });
                    if (!cur.pieces.empty()) strokes.push_back(std::move(cur));
                    cur = Stroke{};
                };
                for (int r = 0; r < int(runs.size()); r = runs[std::size_t(r)].next) {
                    const ValueRun& run = runs[std::size_t(r)];
                    set.values.insert(set.values.end(), run.len, std::uint16_t(run.value));
                    const int v = run.value;
                    if (v > 0) {
                        const double sv = sv_of(run.start);
                        if (prev == 0) {
                            cur.line = k;
                            cur.s0 = sv;
                            cur.pieces.push_back(piece(base + sv * dir, base + sv * dir, v));
                        } else if (v != prev) {
                            const Eigen::Vector2d mid =
                                base + (0.5 * (sv + sv_of(run.start - 1))) * dir;
                            cur.pieces.back().b = mid;
                            cur.pieces.push_back(piece(mid, base + sv * dir, v));
                        }
                        cur.s1 = sv_of(run.start + run.len - 1);
                    } else if (prev > 0) {
                        close();
                    }
                    prev = v;
                    q_end = run.start + run.len;
                }
                if (prev > 0) close();
                samples.size = std::uint32_t(set.values.size() - samples.begin);
            }
            return strokes;
        };
        // strokes[0]: set A, strokes[1]: set B. The two are independent (each writes its own
        // LineSet): one per worker.
        std::vector<Stroke> strokes[2];
        laser_detail::parallel_chunks(2, threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k)
                strokes[k] = k ? build_strokes(0.0, false) : build_strokes(0.5, true);
        });
        // (3) Order: contours (nearest first), then each hatch set as a serpentine.
        std::vector<PathPolyline> polylines;
        Eigen::Vector2d at = !contour_marks.empty() ? contour_marks.front().points.front()
                             : !strokes[0].empty()  ? strokes[0].front().start()
                                                    : o;
        {
            std::vector<char> used(contour_marks.size(), 0);
            for (std::size_t left = contour_marks.size(); left; --left) {
                int pick = -1;
                bool rev = false;
                double best = std::numeric_limits<double>::infinity();
                for (int q = 0; q < int(contour_marks.size()); ++q) {
                    if (used[std::size_t(q)]) continue;
                    const auto& pts = contour_marks[std::size_t(q)].points;
                    const double ds = (pts.front() - at).squaredNorm(),
                                 dl = (pts.back() - at).squaredNorm();
                    if (ds < best) {
                        best = ds;
                        pick = q;
                        rev = false;
                    }
                    if (dl < best) {
                        best = dl;
                        pick = q;
                        rev = true;
                    }
                }
                if (pick < 0) break;  // (never: an unused mark is left)
                used[std::size_t(pick)] = 1;
                ContourMark& m = contour_marks[std::size_t(pick)];
                if (rev) std::reverse(m.points.begin(), m.points.end());
                at = m.points.back();
                polylines.push_back(contour_polyline(m, im.frame, h_focus));
            }
        }
        const Eigen::Vector2d after_contours = at;
        std::vector<std::pair<const HatchPiece*, bool>> hatch_order;  // (piece, reversed)
        // Each set is a serpentine from where the contours end; the two are independent.
        std::vector<std::pair<int, bool>> orders[2];
        laser_detail::parallel_chunks(2, threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k)
                orders[k] =
                    order_strokes(strokes[k], after_contours, 4 * spacing + 2 * sample, spacing);
        });
        for (int k_set = 0; k_set < 2; ++k_set) {
            for (const auto& [k, rev] : orders[k_set]) {
                const Stroke& st = strokes[k_set][std::size_t(k)];
                if (!rev) {
                    for (const HatchPiece& m : st.pieces) hatch_order.push_back({&m, false});
                } else {
                    for (auto it = st.pieces.rbegin(); it != st.pieces.rend(); ++it)
                        hatch_order.push_back({&*it, true});
                }
            }
        }
        const std::size_t n_contours = polylines.size();
        polylines.resize(n_contours + hatch_order.size());
        laser_detail::parallel_chunks(
            hatch_order.size(), threads, [&](std::size_t b, std::size_t e) {
                for (std::size_t q = b; q < e; ++q)
                    polylines[n_contours + q] = hatch_polyline(
                        *hatch_order[q].first, hatch_order[q].second, im.frame, h_focus);
            });
        if (polylines.empty()) {
            // Nothing markable (all within the clearance): the layer changes nothing.
            continue;
        }
        // (4) The hatch's dose, read from the lines' samples: across the lines a normalised
        // groove kernel (each line within the groove's radius weighs (R² - y²)^{3/2}, the
        // weights of the whole lattice summing to one, so uniform counts give exactly their
        // passes, free of the ripple the interlacing cancels anyway, while a line with more
        // passes reaches its neighbours as far as the real groove does); along a line the
        // samples' values, linearly interpolated. With the contour's grooves the layer's dose
        // is consumed: the surface model moves on.
        // Dose lands within the groove's radius (two columns, in each direction) of a marked
        // column: a column with a count within two columns in its row (rows of the dilated
        // blocks; outside them the counts are zero), then within two rows of such a column.
        const BlockMask dose_mask = hatch_mask.dilated();
        // A column's coordinates along and across the lines, (a, b) - o dotted with dir and nrm,
        // as sums of per-row and per-column terms (the dot products' own order of operations).
        along_i.resize(std::size_t(g.na));
        across_i.resize(std::size_t(g.na));
        along_j.resize(std::size_t(g.nb));
        across_j.resize(std::size_t(g.nb));
        for (int i = 0; i < g.na; ++i) {
            along_i[std::size_t(i)] = (g.a(i) - o.x()) * dir.x();
            across_i[std::size_t(i)] = (g.a(i) - o.x()) * nrm.x();
        }
        for (int j = 0; j < g.nb; ++j) {
            along_j[std::size_t(j)] = (g.b(j) - o.y()) * dir.y();
            across_j[std::size_t(j)] = (g.b(j) - o.y()) * nrm.y();
        }
        for_each_flagged(dose_mask, hr, threads, [&](int i, int j) {
            bool marked = false;
            for (int ni = std::max(hr.i0, i - 2); ni <= std::min(hr.i1, i + 2) && !marked; ++ni)
                marked = f.hatch_count[g.index(ni, j)] > 0;
            f.row_marked[g.index(i, j)] = marked ? 1 : 0;
        });
        for_each_flagged(dose_mask, hr, threads, [&](int i, int j) {
            const std::size_t c = g.index(i, j);
            bool near = false;
            for (int nj = std::max(hr.j0, j - 2); nj <= std::min(hr.j1, j + 2) && !near; ++nj)
                near = dose_mask.at(i, nj) && f.row_marked[g.index(i, nj)] != 0;
            if (!near) return;
            const double sq = (along_i[std::size_t(i)] + along_j[std::size_t(j)] - os_lo) / sample;
            const double across = across_i[std::size_t(i)] + across_j[std::size_t(j)];
            const int q0 = int(std::floor(sq));
            const double fq = sq - q0;
            double passes = 0.0;
            for (const LineSet* set : {&set_a, &set_b}) {
                const double u = across / spacing - set->phase;
                const double fl = std::floor(u);
                const double x = (u - fl) * kWeightBins;
                const int bin = std::min(int(x), kWeightBins - 1);
                const double tb = x - bin;
                const double* w0 = &weight_table[std::size_t(bin) * std::size_t(n_offsets)];
                const double* w1 = w0 + n_offsets;
                double sum = 0.0;
                const auto [d_begin, d_end] = weight_span[std::size_t(bin)];
                for (int d = d_begin; d < d_end; ++d) {
                    const double wgt = (1 - tb) * w0[d] + tb * w1[d];
                    if (!(wgt > 0)) continue;
                    const int idx = int(fl) + d_lo + d - set->k_lo;
                    if (idx < 0 || idx >= int(set->lines.size())) continue;
                    const LineSamples& ls = set->lines[std::size_t(idx)];
                    if (ls.size == 0) continue;
                    const std::uint16_t* line_values = set->values.data() + ls.begin;
                    const auto value = [&](int q) {
                        const unsigned slot = unsigned(q - ls.m0);
                        return slot < ls.size ? double(line_values[slot]) : 0.0;
                    };
                    sum += wgt * ((1 - fq) * value(q0) + fq * value(q0 + 1));
                }
                passes += sum;
            }
            if (passes > 0) {
                dose.enamel[c] += float(passes * de);
                dose.dentine[c] += float(passes * dd);
            }
        });
        dose.i0 = std::min(dose.i0, hr.i0);
        dose.i1 = std::max(dose.i1, hr.i1);
        dose.j0 = std::min(dose.j0, hr.j0);
        dose.j1 = std::max(dose.j1, hr.j1);
        if (dose.i1 >= dose.i0) {
            // Every groove lands within three columns of a column with need (work), the hatch's
            // within hatch_mask.dilated(): both inside src.
            const Rect dr{dose.i0, dose.i1, dose.j0, dose.j1};
            for_each_flagged(src, dr, threads, [&](int i, int j) {
                const std::size_t c = g.index(i, j);
                if (dose.enamel[c] > 0 || dose.dentine[c] > 0) {
                    cols.consume(c, dose.enamel[c], dose.dentine[c]);
                    f.stale[c] = 1;
                    dose.enamel[c] = dose.dentine[c] = 0.0f;
                }
            });
        }
        dose.i0 = dose.j0 = std::numeric_limits<int>::max();
        dose.i1 = dose.j1 = -1;
        PathLayer layer;
        layer.index = int(path.layers.size());
        layer.direction = im.beam;
        layer.hatch_angle_rad = theta;
        layer.mark_speed_mm_s = laser.scan_speed_mm_s;
        layer.jump_speed_mm_s = laser.jump_speed_mm_s;
        // The focal plane through the middle of the slab; its point on the long axis.
        const Eigen::Vector3d plane_point = im.frame.to_world(0, 0, h_focus);
        const double denom = im.axis.direction.dot(im.frame.w);
        const double t =
            std::abs(denom) > 1e-9 ? (plane_point - im.axis.origin).dot(im.frame.w) / denom : 0.0;
        layer.focus = im.axis.origin + t * im.axis.direction;
        layer.polylines = std::move(polylines);
        int passes = 1;
        for (const PathPolyline& pl : layer.polylines) passes = std::max(passes, pl.last_pass);
        layer.passes = passes;
        path.layers.push_back(std::move(layer));
    }
    // What the model leaves: material above the floors.
    double residual = 0.0;
    for (std::size_t c = 0; c < n; ++c)
        if (!cols.empty(c)) residual += cols.thickness_above(c, floor[c]);
    path.predicted_residual_mm3 = residual * g.pitch * g.pitch;
    (void)report;
    path.totals = summarize_path(path);
    progress.report(1.0, "planned");
    return path;
}

Result<LaserPath> plan_laser_path(const TriMesh& original, const TriMesh& prepared,
                                  const Axis& axis, const LaserParameters& laser,
                                  const LaserPlanOptions& options, const TriMesh* enamel,
                                  Report* report, const Progress& progress) {
    auto planner =
        LaserPlanner::create(original, prepared, axis, options, enamel, report, progress);
    if (!planner) return planner.error();
    return planner->plan(laser, report, progress);
}

Result<int> append_finishing_jobs(LaserPath& job, const TriMesh& original, const TriMesh& prepared,
                                  const Axis& axis, const LaserPlanOptions& options,
                                  const FinishingOptions& finishing, const TriMesh* enamel,
                                  const Progress& progress) {
    if (finishing.rounds < 0 || finishing.rounds > 8)
        return Error{
            ErrorCode::InvalidInput,
            "finishing: rounds = " + std::to_string(finishing.rounds) + " is outside [0, 8]"};
    int added = 0;
    // One simulator for all rounds: each round's scan is the job so far, and the next round's
    // layers extend it (run() simulates only what was added).
    std::optional<AblationSimulator> sim;
    for (int r = 0; r < finishing.rounds; ++r) {
        if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
        const double f0 = double(r) / finishing.rounds, df = 1.0 / finishing.rounds;
        const std::string what = "finishing job " + std::to_string(r + 1) + " of " +
                                 std::to_string(finishing.rounds) + ": ";
        progress.report(f0, what + "scanning the result so far");
        // (The simulator keeps its own clock: the totals are summed once, at the end.)
        auto so_far = std::make_shared<const LaserPath>(job);
        if (!sim) {
            AblationOptions scan;
            scan.voxel_mm = finishing.scan_voxel_mm;
            scan.threads = finishing.threads;
            auto created = AblationSimulator::create(original, so_far, scan, enamel);
            if (!created) return created.error();
            sim.emplace(std::move(*created));
        } else if (auto ok = sim->extend(so_far); !ok) {
            return ok.error();
        }
        if (auto ok = sim->run(Progress{{}, progress.cancel}); !ok) return ok.error();
        progress.report(f0 + 0.5 * df, what + "planning from the scan");
        LaserPlanOptions fo = options;
        fo.junction_guard_cells = finishing.junction_guard_cells;
        fo.threads = finishing.threads;
        auto planner = LaserPlanner::create_finishing(*sim, prepared, axis, fo);
        if (!planner) return planner.error();
        auto more = planner->plan(job.laser, nullptr, Progress{{}, progress.cancel});
        if (!more) return more.error();
        if (more->layers.empty()) break;
        job.finishing_starts.push_back(int(job.layers.size()));
        for (PathLayer& l : more->layers) {
            l.index = int(job.layers.size());
            job.layers.push_back(std::move(l));
        }
        job.predicted_residual_mm3 = more->predicted_residual_mm3;
        ++added;
    }
    job.totals = summarize_path(job);
    progress.report(1.0, "finished");
    return added;
}

}  // namespace crownprep::geo
