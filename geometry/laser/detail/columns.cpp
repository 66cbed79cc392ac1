#include "geometry/laser/detail/columns.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <optional>
#include <thread>
#include <type_traits>

#include "geometry/volume/iso_surface.h"
#include "geometry/volume/triangle_columns.h"
#include "geometry/volume/voxelize.h"

namespace crownprep::geo::laser_detail {

BeamFrame make_frame(const Eigen::Vector3d& beam_direction, const Eigen::Vector3d& origin) {
    BeamFrame f;
    f.origin = origin;
    f.w = -beam_direction.normalized();
    // u: the world axis least aligned with w, made orthogonal (deterministic for a direction).
    Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d aw = f.w.cwiseAbs();
    if (aw.x() > aw.y() && aw.z() >= aw.y())
        ref = Eigen::Vector3d::UnitY();
    else if (aw.x() > aw.z() && aw.y() > aw.z())
        ref = Eigen::Vector3d::UnitZ();
    f.u = (ref - ref.dot(f.w) * f.w).normalized();
    f.v = f.w.cross(f.u);
    return f;
}

Result<ColumnGrid> grid_covering(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double pitch,
                                 double margin, std::size_t max_columns) {
    if (!(pitch > 0) || !std::isfinite(pitch))
        return Error{ErrorCode::InvalidInput, "column grid: pitch must be > 0"};
    if (!lo.allFinite() || !hi.allFinite() || !(hi.x() >= lo.x()) || !(hi.y() >= lo.y()))
        return Error{ErrorCode::InvalidInput, "column grid: empty or non-finite extent"};
    ColumnGrid g;
    g.pitch = pitch;
    const double wa = hi.x() - lo.x() + 2 * margin, wb = hi.y() - lo.y() + 2 * margin;
    const double na = std::ceil(wa / pitch) + 1, nb = std::ceil(wb / pitch) + 1;
    if (na * nb > double(max_columns))
        return Error{ErrorCode::InvalidInput, "column grid: " + std::to_string(long(na)) + " x " +
                                                  std::to_string(long(nb)) + " columns at " +
                                                  std::to_string(pitch) +
                                                  " mm exceed the limit; use a coarser resolution"};
    g.na = int(na);
    g.nb = int(nb);
    // Centre the grid on the extent.
    g.a0 = 0.5 * (lo.x() + hi.x()) - 0.5 * (g.na - 1) * pitch;
    g.b0 = 0.5 * (lo.y() + hi.y()) - 0.5 * (g.nb - 1) * pitch;
    return g;
}

BoundingBox frame_bounds(const MeshArrays& mesh, const BeamFrame& frame) {
    BoundingBox box;
    for (const auto& p : mesh.positions) box.extend(frame.to_frame(p));
    return box;
}

Result<ColumnIntervals> cast_columns(const MeshArrays& mesh, const BeamFrame& frame,
                                     const ColumnGrid& grid, const Progress& progress) {
    std::vector<Eigen::Vector3d> q(mesh.positions.size());
    for (std::size_t v = 0; v < q.size(); ++v) {
        if (!mesh.positions[v].allFinite())
            return Error{ErrorCode::InvalidInput, "vertex " + std::to_string(v) + " is not finite"};
        const Eigen::Vector3d f = frame.to_frame(mesh.positions[v]);
        q[v] = {(f.x() - grid.a0) / grid.pitch, (f.y() - grid.b0) / grid.pitch, f.z()};
    }
    for (const auto& t : mesh.triangles)
        for (auto i : t)
            if (i >= q.size()) return Error{ErrorCode::InvalidInput, "triangle index out of range"};
    const std::size_t n = grid.size();
    std::vector<std::uint32_t> count(n + 1, 0);
    for (const auto& t : mesh.triangles)
        for_each_triangle_column(q[t[0]], q[t[1]], q[t[2]], grid.na, grid.nb,
                                 [&](int i, int j, double) { ++count[grid.index(i, j)]; });
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    std::vector<std::uint32_t> start(n + 1, 0);
    for (std::size_t c = 0; c < n; ++c) start[c + 1] = start[c] + count[c];
    std::vector<double> hits(start[n]);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& t : mesh.triangles)
        for_each_triangle_column(
            q[t[0]], q[t[1]], q[t[2]], grid.na, grid.nb,
            [&](int i, int j, double h) { hits[fill[grid.index(i, j)]++] = h; });
    ColumnIntervals out;
    out.offset.resize(n + 1);
    out.z.reserve(hits.size());
    std::uint32_t intervals = 0;
    for (std::size_t c = 0; c < n; ++c) {
        out.offset[c] = intervals;
        auto b = hits.begin() + start[c], e = hits.begin() + start[c + 1];
        std::sort(b, e, std::greater<double>());
        std::size_t k = std::size_t(e - b);
        if (k % 2) {
            ++out.odd_columns;
            --k;  // drop the lowest crossing: the top surface, which the beam sees, is kept
        }
        for (std::size_t s = 0; s < k; s += 2) {
            const float top = float(b[std::ptrdiff_t(s)]), bot = float(b[std::ptrdiff_t(s + 1)]);
            if (!(top > bot)) continue;  // a grazing double hit: no material
            out.z.push_back(top);
            out.z.push_back(bot);
            ++intervals;
        }
    }
    out.offset[n] = intervals;
    return out;
}

double MaterialColumns::passes_to(std::size_t c, double target, double pe, double pd) const {
    double passes = 0.0;
    for (std::uint32_t s = cursor[c]; s < offset[c + 1]; ++s) {
        const Segment& seg = segments[s];
        const double top = s == cursor[c] ? double(live_top[c]) : double(seg.top);
        if (top <= target) break;
        const double th = top - std::max(double(seg.bottom), target);
        passes += th / (seg.tissue == Tissue::Enamel ? pe : pd);
    }
    return passes;
}

double MaterialColumns::thickness_above(std::size_t c, double target) const {
    double th = 0.0;
    for (std::uint32_t s = cursor[c]; s < offset[c + 1]; ++s) {
        const Segment& seg = segments[s];
        const double top = s == cursor[c] ? double(live_top[c]) : double(seg.top);
        if (top <= target) break;
        th += top - std::max(double(seg.bottom), target);
    }
    return th;
}

double MaterialColumns::remaining(std::size_t c) const {
    double th = 0.0;
    for (std::uint32_t s = cursor[c]; s < offset[c + 1]; ++s)
        th += (s == cursor[c] ? double(live_top[c]) : double(segments[s].top)) - segments[s].bottom;
    return th;
}

void MaterialColumns::reset_live() {
    const std::size_t n = offset.size() - 1;
    cursor.assign(offset.begin(), offset.end() - 1);
    live_top.resize(n);
    for (std::size_t c = 0; c < n; ++c)
        live_top[c] = offset[c] < offset[c + 1] ? segments[offset[c]].top : 0.0f;
}

void append_segment(std::vector<Segment>& out, std::size_t first, const Segment& seg) {
    if (!(seg.top > seg.bottom)) return;
    if (out.size() > first && out.back().tissue == seg.tissue && out.back().bottom == seg.top)
        out.back().bottom = seg.bottom;
    else
        out.push_back(seg);
}

double MaterialColumns::consume(std::size_t c, double de, double dd) {
    double phi = 1.0, removed = 0.0;
    const std::uint32_t end = offset[c + 1];
    while (cursor[c] < end && phi > 0) {
        const Segment& seg = segments[cursor[c]];
        const double full = seg.tissue == Tissue::Enamel ? de : dd;
        if (!(full > 0)) break;
        const double dose = phi * full;
        const double th = double(live_top[c]) - double(seg.bottom);
        if (dose < th) {
            live_top[c] = float(double(live_top[c]) - dose);
            removed += dose;
            break;
        }
        removed += th;
        phi -= th / full;
        ++cursor[c];
        if (cursor[c] < end) live_top[c] = segments[cursor[c]].top;
    }
    return removed;
}

Result<MeshArrays> dentine_core(const TriMesh& tooth, const BeamFrame& frame, double thickness,
                                double, double) {
    // The whole tooth on a lattice anchored at the frame's origin: the planner and the
    // simulator (same tooth, same beam, same frame) get the same core, so they agree on where
    // a column crosses from enamel (4 um a pass) into dentine (9 um a pass).
    const MeshArrays soup = to_arrays(tooth);
    const BoundingBox fb = frame_bounds(soup, frame);
    const double pitch = std::clamp(thickness / 8.0, 0.03, 0.1);
    VoxelGrid g;
    g.spacing_mm = Eigen::Vector3d::Constant(pitch);
    g.direction.col(0) = frame.u;
    g.direction.col(1) = frame.v;
    g.direction.col(2) = frame.w;
    Eigen::Vector3d lo, hi;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::floor(fb.min[a] / pitch - 2) * pitch;
        hi[a] = std::ceil(fb.max[a] / pitch + 2) * pitch;
        g.dims[std::size_t(a)] = int(std::lround((hi[a] - lo[a]) / pitch)) + 1;
    }
    g.origin_mm = frame.to_world(lo.x(), lo.y(), lo.z());
    // The cells that straddle the core's surface have every corner inside, within a voxel
    // diagonal of depth `thickness`. Where that is deeper than the field's exact band, the
    // inside's depth alone gives them their values (a thinner shell takes the whole field).
    SignedDistanceOptions sdo;
    sdo.inside_depth_only =
        thickness - std::sqrt(3.0) * pitch > signed_distance_band_mm(g, sdo) + pitch;
    auto sd = signed_distance_field(tooth, Eigen::Isometry3d::Identity(), g, sdo);
    if (!sd) return sd.error();
    std::vector<float>& f = *sd;
    for (float& x : f) x = -x;  // inside the tooth positive: the core is f >= thickness
    IsoSurfaceOptions iso;
    iso.threads = 1;
    return extract_iso_surface(g, f, thickness, iso);
}

namespace {

/// Splits [top, bottom] by the intervals `cut` (top first) into pieces labelled by inside/outside.
void split_interval(float top, float bottom, const ColumnIntervals& cut, std::size_t c, Tissue in,
                    Tissue out, std::vector<Segment>& dst) {
    float at = top;
    for (std::uint32_t k = 0; k < cut.count(c) && at > bottom; ++k) {
        const float ct = cut.top(c, k), cb = cut.bottom(c, k);
        if (cb >= at) continue;
        if (ct <= bottom) break;
        if (ct < at) {
            dst.push_back({at, std::max(ct, bottom), out});
            at = std::max(ct, bottom);
        }
        if (at > bottom) {
            const float lo = std::max(cb, bottom);
            if (at > lo) dst.push_back({at, lo, in});
            at = lo;
        }
    }
    if (at > bottom) dst.push_back({at, bottom, out});
}

}  // namespace

Result<MaterialColumns> build_material_columns(const MeshArrays& tooth, const TriMesh* tooth_mesh,
                                               const BeamFrame& frame, const ColumnGrid& grid,
                                               const TissueSource& tissue, Report* report,
                                               const Progress& progress,
                                               const ColumnIntervals* tooth_columns) {
    ColumnIntervals cast;
    const ColumnIntervals* T = tooth_columns;
    if (!T) {
        auto c = cast_columns(tooth, frame, grid, progress);
        if (!c) return c.error();
        cast = std::move(*c);
        T = &cast;
    }
    if (T->odd_columns && report)
        report->warn(std::to_string(T->odd_columns) +
                     " beam column(s) crossed the tooth surface an odd number of times (is the "
                     "mesh closed?)");
    ColumnIntervals S;
    bool have_split = false;
    Tissue in = Tissue::Enamel, out = Tissue::Dentine;
    if (tissue.enamel) {
        auto E = cast_columns(*tissue.enamel, frame, grid, progress);
        if (!E) return E.error();
        S = std::move(*E);
        have_split = true;
    } else if (tissue.enamel_thickness_mm > 0) {
        if (!tooth_mesh)
            return Error{ErrorCode::Internal, "material columns: no tooth mesh for the core"};
        std::optional<Result<MeshArrays>> computed;
        const MeshArrays* core = tissue.core;
        if (!core) {
            computed.emplace(dentine_core(*tooth_mesh, frame, tissue.enamel_thickness_mm,
                                          tissue.h_min, tissue.h_max));
            if (!*computed) return computed->error();
            core = &**computed;
        }
        in = Tissue::Dentine;
        out = Tissue::Enamel;
        if (!core->triangles.empty()) {
            auto C = cast_columns(*core, frame, grid, progress);
            if (!C) return C.error();
            S = std::move(*C);
        } else {
            S.offset.assign(grid.size() + 1, 0);
        }
        have_split = true;
    }
    MaterialColumns m;
    m.grid = grid;
    const std::size_t n = grid.size();
    m.offset.resize(n + 1);
    m.segments.reserve(T->z.size() / 2 + T->z.size() / 4);
    std::vector<Segment> tmp;

    for (std::size_t c = 0; c < n; ++c) {
        m.offset[c] = std::uint32_t(m.segments.size());
        for (std::uint32_t k = 0; k < T->count(c); ++k) {
            tmp.clear();
            const float top = T->top(c, k), bot = T->bottom(c, k);
            if (!have_split) {
                tmp.push_back({top, bot, Tissue::Dentine});
            } else {
                split_interval(top, bot, S, c, in, out, tmp);
            }
            for (const Segment& seg : tmp) append_segment(m.segments, m.offset[c], seg);
        }
    }
    m.offset[n] = std::uint32_t(m.segments.size());
    m.reset_live();
    return m;
}

namespace {

constexpr int kGrooveBins = 4096;

/// The physical track of a profile, scaled.
struct GrooveKernel {
    const TrackProfile* profile;
    double scale;
    double radius() const { return profile->radius_mm; }
    double operator()(double x, double y, double len) const {
        return scale * track_depth_mm(*profile, x, y, len);
    }
};

/// The planner's ripple-free stand-in: a tent of half-width h across (a lattice of tracks
/// spaced h sums to exactly one pass), linear ramps of width h at the ends (consecutive pieces
/// of a line sum to one).
struct TentKernel {
    double h, inv_h;
    explicit TentKernel(double spacing) : h(spacing), inv_h(1.0 / spacing) {}
    double radius() const { return h; }
    double operator()(double x, double y, double len) const {
        const double across = 1.0 - std::abs(y) * inv_h;
        if (!(across > 0)) return 0.0;
        const double ramp = std::min(x, len - x) * inv_h + 0.5;  // 0 at h/2 beyond an end
        return across * std::clamp(ramp, 0.0, 1.0);
    }
};

/// The rasterizer proper: rows [row0, row1), K kernels into K arrays, bbox = {i0, i1, j0, j1}.
/// A track's capsule is x in [-R, len + R], |y| <= R with x = ra·dx + rb·dy, y = -ra·dy + rb·dx
/// and (ra, rb) = (a, b) - from; per row (fixed rb) each bound is linear in rb, so the row's
/// column range costs a few multiplications.
template <int K, class Kernel>
void rasterize_rows(const ColumnGrid& grid, const std::vector<Track>& tracks,
                    const std::array<Kernel, K>& kernel, const std::array<float*, K>& out, int row0,
                    int row1, std::array<int, 4>& bbox) {
    double R = 0.0;
    for (const Kernel& k : kernel) R = std::max(R, k.radius());
    if (!(R > 0)) return;
    const double p = grid.pitch, inv_p = 1.0 / p;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    int bi0 = bbox[0], bi1 = bbox[1], bj0 = bbox[2], bj1 = bbox[3];
    // The two tissues' grooves (the simulator's case): away from a track's ends (|along| and
    // |len - along| >= R) a groove's depth depends only on the distance y from its centre line,
    // scale·coef·(4/3)·(R_k² - y²)^{3/2}; tabulated in y² (kGrooveBins bins, linear between
    // them: error < 1e-5 of the centre depth), it costs a lookup instead of two square roots.
    constexpr bool kPair = K == 2 && std::is_same_v<Kernel, GrooveKernel>;
    std::vector<double> pair_table;
    double pair_inv_h = 0.0;
    if constexpr (kPair) {
        pair_table.assign(2 * (kGrooveBins + 2), 0.0);
        const double h = R * R / kGrooveBins;
        pair_inv_h = 1.0 / h;
        for (int b = 0; b <= kGrooveBins + 1; ++b)
            for (int k = 0; k < 2; ++k) {
                const TrackProfile& pr = *kernel[std::size_t(k)].profile;
                const double a2 = pr.radius_mm * pr.radius_mm - b * h;
                pair_table[std::size_t(2 * b + k)] = a2 > 0 ? kernel[std::size_t(k)].scale *
                                                                  pr.coefficient_per_mm *
                                                                  (4.0 / 3.0) * a2 * std::sqrt(a2)
                                                            : 0.0;
            }
    }
    for (const Track& t : tracks) {
        const Eigen::Vector2d dv = t.to - t.from;
        const double len = dv.norm();
        if (!(len > 1e-12) || !(t.weight > 0)) continue;
        const double dx = dv.x() / len, dy = dv.y() / len;
        const int ja =
            std::max(row0, int(std::ceil((std::min(t.from.y(), t.to.y()) - R - grid.b0) * inv_p)));
        const int jb = std::min(
            row1 - 1, int(std::floor((std::max(t.from.y(), t.to.y()) + R - grid.b0) * inv_p)));
        if (jb < ja) continue;
        // Bounds on ra as lines in rb: from x (when dx != 0) and from y (when dy != 0).
        const bool has_x = std::abs(dx) > 1e-12, has_y = std::abs(dy) > 1e-12;
        const double ix = has_x ? 1.0 / dx : 0.0, iy = has_y ? 1.0 / dy : 0.0;
        bool any_row = false;
        int ti0 = std::numeric_limits<int>::max(), ti1 = -1, tj0 = std::numeric_limits<int>::max(),
            tj1 = -1;
        for (int j = ja; j <= jb; ++j) {
            const double rb = grid.b(j) - t.from.y();
            double lo = -kInf, hi = kInf;
            if (has_x) {
                double r0 = (-R - rb * dy) * ix, r1 = (len + R - rb * dy) * ix;
                if (r0 > r1) std::swap(r0, r1);
                lo = std::max(lo, r0);
                hi = std::min(hi, r1);
            } else if (rb * dy < -R || rb * dy > len + R) {
                continue;
            }
            if (has_y) {
                // -R <= -ra·dy + rb·dx <= R  <=>  (rb·dx - R)/dy <= ra <= (rb·dx + R)/dy (dy > 0).
                double r0 = (rb * dx - R) * iy, r1 = (rb * dx + R) * iy;
                if (r0 > r1) std::swap(r0, r1);
                lo = std::max(lo, r0);
                hi = std::min(hi, r1);
            } else if (std::abs(rb * dx) > R) {
                continue;
            }
            if (!(hi >= lo)) continue;
            const int ia = std::max(0, int(std::ceil((t.from.x() + lo - grid.a0) * inv_p)));
            const int ib =
                std::min(grid.na - 1, int(std::floor((t.from.x() + hi - grid.a0) * inv_p)));
            if (ib < ia) continue;
            const std::size_t row = std::size_t(grid.na) * std::size_t(j);
            double ra = grid.a(ia) - t.from.x();
            bool any = false;
            for (int i = ia; i <= ib; ++i, ra += p) {
                const double x = ra * dx + rb * dy, y = -ra * dy + rb * dx;
                if constexpr (kPair) {
                    if (x >= R && len - x >= R) {
                        const double sy = y * y * pair_inv_h;
                        if (!(sy < kGrooveBins)) continue;
                        const int b = int(sy);
                        const double f = sy - b;
                        const double* e = &pair_table[std::size_t(2 * b)];
                        const double d0 = e[0] + f * (e[2] - e[0]), d1 = e[1] + f * (e[3] - e[1]);
                        if (d0 > 0) out[0][row + std::size_t(i)] += float(t.weight * d0);
                        if (d1 > 0) out[1][row + std::size_t(i)] += float(t.weight * d1);
                        any |= d0 > 0 || d1 > 0;
                        continue;
                    }
                }
                for (int k = 0; k < K; ++k) {
                    const double d = kernel[std::size_t(k)](x, y, len);
                    if (d > 0) {
                        out[std::size_t(k)][row + std::size_t(i)] += float(t.weight * d);
                        any = true;
                    }
                }
            }
            if (any) {
                any_row = true;
                ti0 = std::min(ti0, ia);
                ti1 = std::max(ti1, ib);
                tj0 = std::min(tj0, j);
                tj1 = std::max(tj1, j);
            }
        }
        if (any_row) {
            bi0 = std::min(bi0, ti0);
            bi1 = std::max(bi1, ti1);
            bj0 = std::min(bj0, tj0);
            bj1 = std::max(bj1, tj1);
        }
    }
    bbox = {bi0, bi1, bj0, bj1};
}

void merge_box(DoseField& dose, const std::array<int, 4>& bb) {
    dose.i0 = std::min(dose.i0, bb[0]);
    dose.i1 = std::max(dose.i1, bb[1]);
    dose.j0 = std::min(dose.j0, bb[2]);
    dose.j1 = std::max(dose.j1, bb[3]);
}

constexpr std::array<int, 4> kEmptyBox{std::numeric_limits<int>::max(), -1,
                                       std::numeric_limits<int>::max(), -1};

}  // namespace

void rasterize_tracks(const ColumnGrid& grid, const std::vector<Track>& tracks,
                      const TrackProfile& pe, const TrackProfile& pd, DoseField& dose, int row0,
                      int row1) {
    std::array<int, 4> bb = kEmptyBox;
    rasterize_rows<2, GrooveKernel>(grid, tracks, {GrooveKernel{&pe, 1.0}, GrooveKernel{&pd, 1.0}},
                                    {dose.enamel.data(), dose.dentine.data()}, row0, row1, bb);
    merge_box(dose, bb);
}

namespace {

/// Splits the rows the tracks span into `threads` bands (each worker owns one, so no two write
/// the same column) and runs `run(row0, row1, bbox)` on each.
template <class Run>
void in_row_bands(const ColumnGrid& grid, const std::vector<Track>& tracks, double R, int threads,
                  DoseField& dose, Run&& run) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Track& t : tracks) {
        lo = std::min({lo, t.from.y(), t.to.y()});
        hi = std::max({hi, t.from.y(), t.to.y()});
    }
    const int j_lo = std::clamp(int(std::floor((lo - R - grid.b0) / grid.pitch)), 0, grid.nb);
    const int j_hi = std::clamp(int(std::ceil((hi + R - grid.b0) / grid.pitch)) + 1, j_lo, grid.nb);
    std::vector<std::pair<int, int>> bands(static_cast<std::size_t>(threads));
    for (int k = 0; k < threads; ++k)
        bands[std::size_t(k)] = {j_lo + int(std::int64_t(j_hi - j_lo) * k / threads),
                                 j_lo + int(std::int64_t(j_hi - j_lo) * (k + 1) / threads)};
    bands.front().first = 0;
    bands.back().second = grid.nb;
    std::vector<std::array<int, 4>> boxes(static_cast<std::size_t>(threads), kEmptyBox);
    parallel_chunks(std::size_t(threads), threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) run(bands[k].first, bands[k].second, boxes[k]);
    });
    for (const auto& bb : boxes) merge_box(dose, bb);
}

}  // namespace

void rasterize_tracks_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                               const TrackProfile& pe, const TrackProfile& pd, DoseField& dose,
                               int threads) {
    threads = std::max(1, threads);
    if (threads == 1 || tracks.size() < 64) {
        rasterize_tracks(grid, tracks, pe, pd, dose, 0, grid.nb);
        return;
    }
    in_row_bands(grid, tracks, std::max(pe.radius_mm, pd.radius_mm), threads, dose,
                 [&](int r0, int r1, std::array<int, 4>& bb) {
                     rasterize_rows<2, GrooveKernel>(
                         grid, tracks, {GrooveKernel{&pe, 1.0}, GrooveKernel{&pd, 1.0}},
                         {dose.enamel.data(), dose.dentine.data()}, r0, r1, bb);
                 });
}

void rasterize_passes_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                               const TrackProfile& profile, DoseField& dose, int threads) {
    threads = std::max(1, threads);
    const GrooveKernel groove{&profile,
                              profile.pass_depth_mm > 0 ? 1.0 / profile.pass_depth_mm : 0.0};
    const auto run = [&](int r0, int r1, std::array<int, 4>& bb) {
        rasterize_rows<1, GrooveKernel>(grid, tracks, {groove}, {dose.enamel.data()}, r0, r1, bb);
    };
    if (threads == 1 || tracks.size() < 64) {
        std::array<int, 4> bb = kEmptyBox;
        run(0, grid.nb, bb);
        merge_box(dose, bb);
        return;
    }
    in_row_bands(grid, tracks, profile.radius_mm, threads, dose, run);
}

void rasterize_tent_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                             double spacing, DoseField& dose, int threads) {
    threads = std::max(1, threads);
    const TentKernel tent(spacing);
    const auto run = [&](int r0, int r1, std::array<int, 4>& bb) {
        rasterize_rows<1, TentKernel>(grid, tracks, {tent}, {dose.enamel.data()}, r0, r1, bb);
    };
    if (threads == 1 || tracks.size() < 64) {
        std::array<int, 4> bb = kEmptyBox;
        run(0, grid.nb, bb);
        merge_box(dose, bb);
        return;
    }
    in_row_bands(grid, tracks, spacing, threads, dose, run);
}

int worker_count(int requested) {
    if (requested > 0) return requested;
    const unsigned h = std::thread::hardware_concurrency();
    return h ? int(h) : 1;
}

}  // namespace crownprep::geo::laser_detail
