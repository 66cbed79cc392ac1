// Ablation simulation on dexels along the beam: see ablation_simulator.h.
//
// [SECTION] Set-up (frame, columns, per-layer profiles and robot noise, the brick grid)
// [SECTION] Stepping (marks of a time window -> grooves -> consumed doses -> dirty bricks)
// [SECTION] Surface (marching cubes per brick over vertical signed distances, welding)
// [SECTION] Metrics against the design
// [SECTION] One-off run and REPORT.json

#include "geometry/laser/ablation_simulator.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>
#include <unordered_map>

#include "geometry/laser/detail/columns.h"
#include "geometry/spatial/bvh.h"
#include "geometry/mesh_ops/manifold_repair.h"
#include "geometry/volume/iso_surface.h"

namespace crownprep::geo {

using laser_detail::BeamFrame;
using laser_detail::ColumnGrid;
using laser_detail::DoseField;
using laser_detail::MaterialColumns;
using laser_detail::Track;

namespace {

struct LayerRun {
    TrackProfile enamel, dentine;
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();  ///< robot position error in the focal plane
};

/// A column's material as merged intervals (top, bottom), top first.
using Intervals = std::vector<std::pair<float, float>>;

void live_intervals(const MaterialColumns& m, std::size_t c, Intervals& out) {
    out.clear();
    for (std::uint32_t s = m.cursor[c]; s < m.offset[c + 1]; ++s) {
        const float top = s == m.cursor[c] ? m.live_top[c] : m.segments[s].top;
        const float bot = m.segments[s].bottom;
        if (!(top > bot)) continue;
        if (!out.empty() && out.back().second == top)
            out.back().second = bot;
        else
            out.push_back({top, bot});
    }
}

void original_intervals(const MaterialColumns& m, std::size_t c, Intervals& out) {
    out.clear();
    for (std::uint32_t s = m.offset[c]; s < m.offset[c + 1]; ++s) {
        const float top = m.segments[s].top, bot = m.segments[s].bottom;
        if (!out.empty() && out.back().second == top)
            out.back().second = bot;
        else
            out.push_back({top, bot});
    }
}

}  // namespace

struct AblationSimulator::Impl {
    std::shared_ptr<const LaserPath> path;
    PathSchedule schedule;
    AblationOptions options;
    int threads = 1;
    BeamFrame frame;
    MaterialColumns cols;
    DoseField dose;
    std::vector<LayerRun> runs;
    // The robot's errors, drawn layer by layer: kept, so that extend() draws on as a run of the
    // whole job from the start would (the distribution holds a drawn value between calls).
    std::mt19937_64 rng;
    std::normal_distribution<double> normal{0.0, 1.0};
    double t = 0.0;
    double removed = 0.0;
    // The mesh lattice: every m-th dexel column, cubic cells of G; bricks of B cells.
    int m = 1;
    double G = 0.04;
    int B = 16;
    int NI = 0, NJ = 0, NK = 0;
    double z0 = 0.0;
    int nbi = 0, nbj = 0, nbk = 0;
    std::vector<std::uint8_t> dirty;
    bool listed_all = false;

    std::size_t brick_index(int i, int j, int k) const {
        return std::size_t(i) +
               std::size_t(nbi) * (std::size_t(j) + std::size_t(nbj) * std::size_t(k));
    }
    Eigen::Vector2d to_plane(const Eigen::Vector3d& p) const {
        const Eigen::Vector3d f = frame.to_frame(p);
        return {f.x(), f.y()};
    }
    /// Appends the runs of layers runs.size() ... path->layers.size() - 1; returns the largest
    /// groove radius among them.
    double add_layer_runs();
    Result<void> step_to(double t1, const Progress& progress);
    void mark_dirty(std::size_t c, double lo, double hi);
    bool brick_has_surface(int bi, int bj, int bk) const;
    MeshArrays brick_mesh(const BrickKey& b) const;
};

AblationSimulator::AblationSimulator() : impl_(std::make_unique<Impl>()) {}
AblationSimulator::AblationSimulator(AblationSimulator&&) noexcept = default;
AblationSimulator& AblationSimulator::operator=(AblationSimulator&&) noexcept = default;
AblationSimulator::~AblationSimulator() = default;

// =============================================================================================
// [SECTION] Set-up
// =============================================================================================

Result<AblationSimulator> AblationSimulator::create(const TriMesh& tooth,
                                                    std::shared_ptr<const LaserPath> path,
                                                    const AblationOptions& options,
                                                    const TriMesh* enamel, Report* report,
                                                    const Progress& progress) {
    if (!path) return Error{ErrorCode::InvalidInput, "ablation: no path"};
    if (!(options.voxel_mm >= 0.002 && options.voxel_mm <= 0.2))
        return Error{ErrorCode::InvalidInput,
                     "ablation: voxel_mm = " + std::to_string(options.voxel_mm) +
                         " is outside [0.002, 0.2] mm"};
    if (!(options.mesh_voxel_mm == 0 ||
          (options.mesh_voxel_mm >= options.voxel_mm && options.mesh_voxel_mm <= 1.0)))
        return Error{ErrorCode::InvalidInput,
                     "ablation: mesh_voxel_mm must be 0 (automatic) or within [voxel_mm, 1] mm"};
    if (options.brick_cells < 2 || options.brick_cells > 256)
        return Error{ErrorCode::InvalidInput, "ablation: brick_cells must be within [2, 256]"};
    if (options.noise) {
        const RobotNoise& n = *options.noise;
        if (!(n.position_sigma_mm >= 0 && n.position_sigma_mm <= 5) ||
            !(n.focus_sigma_mm >= 0 && n.focus_sigma_mm <= 5))
            return Error{ErrorCode::InvalidInput,
                         "ablation: robot noise sigmas must be within [0, 5] mm"};
    }
    for (std::size_t l = 0; l < path->layers.size(); ++l)
        if ((path->layers[l].direction - path->direction).norm() > 1e-6)
            return Error{ErrorCode::Unsupported,
                         "ablation: layer " + std::to_string(l) +
                             " has another beam direction than the path; the simulator models one "
                             "beam direction per job"};
    if (auto ok = validate_path(*path); !ok) return ok.error();
    const MeshArrays soup = to_arrays(tooth);
    if (soup.triangles.empty())
        return Error{ErrorCode::InvalidInput, "ablation: the tooth mesh has no triangles"};
    for (std::size_t v = 0; v < soup.positions.size(); ++v)
        if (!soup.positions[v].allFinite())
            return Error{ErrorCode::InvalidInput,
                         "ablation: tooth vertex " + std::to_string(v) + " is not finite"};
    MeshArrays enamel_soup;
    if (enamel) {
        enamel_soup = to_arrays(*enamel);
        if (enamel_soup.triangles.empty())
            return Error{ErrorCode::InvalidInput, "ablation: the enamel mesh has no triangles"};
        for (const auto& p : enamel_soup.positions)
            if (!p.allFinite())
                return Error{ErrorCode::InvalidInput, "ablation: an enamel vertex is not finite"};
    }

    AblationSimulator sim;
    Impl& im = *sim.impl_;
    im.path = std::move(path);
    im.schedule = PathSchedule(im.path);
    im.options = options;
    im.threads = laser_detail::worker_count(options.threads);
    const LaserPath& p = *im.path;
    const Eigen::Vector3d centre = bounding_box(tooth).center();
    im.frame = laser_detail::make_frame(p.direction, centre);

    // Per layer: the tissues' grooves (with the robot's focus error) and its position error.
    im.rng.seed(options.noise ? options.noise->seed : 1);
    const double radius = im.add_layer_runs();

    // Mesh lattice: every m-th column.
    const double want =
        options.mesh_voxel_mm > 0 ? options.mesh_voxel_mm : std::max(2 * options.voxel_mm, 0.03);
    im.m = std::max(1, int(std::lround(want / options.voxel_mm)));
    im.G = im.m * options.voxel_mm;
    im.B = options.brick_cells;

    const BoundingBox fb = laser_detail::frame_bounds(soup, im.frame);
    double margin = radius + 3 * im.G;
    if (options.noise) margin += 4 * options.noise->position_sigma_mm;
    auto grid = laser_detail::grid_covering(fb.min.head<2>(), fb.max.head<2>(), options.voxel_mm,
                                            margin, std::size_t(1) << 26);
    if (!grid) return Error{grid.error().code, "ablation: " + grid.error().message};
    progress.report(0.0, "modelling the tooth along the beam");
    laser_detail::TissueSource tissue;
    tissue.enamel = enamel ? &enamel_soup : nullptr;
    tissue.enamel_thickness_mm = p.material.enamel_thickness_mm;
    // Below the job's deepest focal plane (less a margin) the tissue does not matter.
    double deepest = fb.min.z();
    if (!p.layers.empty()) {
        deepest = std::numeric_limits<double>::infinity();
        for (const PathLayer& l : p.layers)
            deepest = std::min(deepest, im.frame.to_frame(l.focus).z());
        deepest -= 1.0;
    }
    tissue.h_min = std::max(deepest, fb.min.z());
    auto cols = laser_detail::build_material_columns(soup, &tooth, im.frame, *grid, tissue, report,
                                                     progress);
    if (!cols) return cols.error();
    im.cols = std::move(*cols);
    im.dose.reset(im.cols.grid.size());

    im.NI = (grid->na - 1) / im.m + 1;
    im.NJ = (grid->nb - 1) / im.m + 1;
    im.z0 = fb.min.z() - 2 * im.G;
    im.NK = int(std::ceil((fb.max.z() + 2 * im.G - im.z0) / im.G)) + 1;
    im.nbi = std::max(1, (im.NI - 2) / im.B + 1);
    im.nbj = std::max(1, (im.NJ - 2) / im.B + 1);
    im.nbk = std::max(1, (im.NK - 2) / im.B + 1);
    im.dirty.assign(std::size_t(im.nbi) * std::size_t(im.nbj) * std::size_t(im.nbk), 0);
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    return sim;
}

double AblationSimulator::Impl::add_layer_runs() {
    const LaserPath& p = *path;
    double radius = 0.0;
    for (std::size_t l = runs.size(); l < p.layers.size(); ++l) {
        LayerRun run;
        double dz = 0.0;
        if (options.noise) {
            run.shift =
                options.noise->position_sigma_mm * Eigen::Vector2d(normal(rng), normal(rng));
            dz = options.noise->focus_sigma_mm * normal(rng);
        }
        run.enamel = track_profile(p.laser, p.material.enamel, dz);
        run.dentine = track_profile(p.laser, p.material.dentine, dz);
        radius = std::max({radius, run.enamel.radius_mm, run.dentine.radius_mm});
        runs.push_back(run);
    }
    return radius;
}

Result<void> AblationSimulator::extend(std::shared_ptr<const LaserPath> longer) {
    Impl& im = *impl_;
    const auto refuse = [](const std::string& why) {
        return Error{ErrorCode::InvalidInput, "ablation: cannot extend the job: " + why};
    };
    if (!longer) return refuse("no path");
    if (auto ok = validate_path(*longer); !ok) return ok.error();
    const LaserPath& p = *im.path;
    if (longer->layers.size() < p.layers.size()) return refuse("it has fewer layers");
    if ((longer->direction - p.direction).norm() > 1e-9) return refuse("another beam direction");
    if (longer->laser != p.laser || longer->material != p.material)
        return refuse("other laser parameters or another material model");
    for (std::size_t l = 0; l < p.layers.size(); ++l)
        if (longer->layers[l].passes != p.layers[l].passes ||
            longer->layers[l].polylines.size() != p.layers[l].polylines.size())
            return refuse("its layer " + std::to_string(l) + " is not this job's");
    im.path = std::move(longer);
    im.schedule = PathSchedule(im.path);
    im.add_layer_runs();
    return {};
}

double AblationSimulator::job_time_s() const {
    return impl_->schedule.total_s();
}
double AblationSimulator::time_s() const {
    return impl_->t;
}
PathSchedule::Position AblationSimulator::position() const {
    return impl_->schedule.locate(impl_->t);
}
const PathSchedule& AblationSimulator::schedule() const {
    return impl_->schedule;
}
double AblationSimulator::removed_mm3() const {
    return impl_->removed;
}
double AblationSimulator::fraction_removed() const {
    return impl_->path->volume_mm3 > 0 ? impl_->removed / impl_->path->volume_mm3 : 0.0;
}
const laser_detail::MaterialColumns& AblationSimulator::columns() const {
    return impl_->cols;
}
const laser_detail::BeamFrame& AblationSimulator::frame() const {
    return impl_->frame;
}
double AblationSimulator::voxel_mm() const {
    return impl_->cols.grid.pitch;
}
double AblationSimulator::mesh_voxel_mm() const {
    return impl_->G;
}

std::size_t AblationSimulator::memory_bytes() const {
    const Impl& im = *impl_;
    return im.cols.offset.capacity() * 4 +
           im.cols.segments.capacity() * sizeof(laser_detail::Segment) +
           im.cols.cursor.capacity() * 4 + im.cols.live_top.capacity() * 4 +
           (im.dose.enamel.capacity() + im.dose.dentine.capacity()) * 4 + im.dirty.capacity();
}

// =============================================================================================
// [SECTION] Stepping
// =============================================================================================

void AblationSimulator::Impl::mark_dirty(std::size_t c, double lo, double hi) {
    const int i = int(c % std::size_t(cols.grid.na)), j = int(c / std::size_t(cols.grid.na));
    if (i % m || j % m) return;  // not a column of the mesh lattice
    const int I = i / m, J = j / m;
    // Brick b holds sample columns [b·B, (b+1)·B]: a column on a boundary is in two.
    const auto range = [&](int s, int count, int& first, int& last) {
        last = std::min(s / B, count - 1);
        first = std::clamp(s % B == 0 ? s / B - 1 : s / B, 0, last);
    };
    int bi0 = 0, bi1 = 0, bj0 = 0, bj1 = 0;
    range(I, nbi, bi0, bi1);
    range(J, nbj, bj0, bj1);
    // Samples within two cells of the change see it (the field is clamped at two cells).
    const double k_lo = (lo - 2 * G - z0) / G, k_hi = (hi + 2 * G - z0) / G;
    const int bk0 = std::clamp(int(std::floor(k_lo)) / B - 1, 0, nbk - 1);
    const int bk1 = std::clamp(int(std::ceil(k_hi)) / B, 0, nbk - 1);
    for (int bk = bk0; bk <= bk1; ++bk)
        for (int bj = std::max(0, bj0); bj <= bj1; ++bj)
            for (int bi = std::max(0, bi0); bi <= bi1; ++bi) dirty[brick_index(bi, bj, bk)] = 1;
}

Result<void> AblationSimulator::Impl::step_to(double t1, const Progress& progress) {
    if (!std::isfinite(t1))
        return Error{ErrorCode::InvalidInput, "ablation: the target time is not finite"};
    t1 = std::min(t1, schedule.total_s());
    if (t1 < t - 1e-9)
        return Error{ErrorCode::InvalidInput,
                     "ablation: cannot go back in time (at " + std::to_string(t) + " s, asked " +
                         std::to_string(t1) + " s); create a new simulator"};
    if (!(t1 > t)) return {};
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    const LaserPath& p = *path;
    // Grooves of the window, grouped by layer (each has its own profile and shift).
    std::vector<Track> tracks;
    int layer = -1;
    const auto flush = [&]() {
        if (layer >= 0 && !tracks.empty()) {
            const LayerRun& run = runs[std::size_t(layer)];
            laser_detail::rasterize_tracks_parallel(cols.grid, tracks, run.enamel, run.dentine,
                                                    dose, threads);
        }
        tracks.clear();
    };
    schedule.visit_marks(t, t1, [&](const PathSchedule::MarkSpan& s) {
        if (s.layer != layer) {
            flush();
            layer = s.layer;
        }
        const PathPolyline& pl = p.layers[std::size_t(s.layer)].polylines[std::size_t(s.polyline)];
        const Eigen::Vector2d a = to_plane(pl.points[std::size_t(s.segment)]);
        const Eigen::Vector2d b = to_plane(pl.points[std::size_t(s.segment) + 1]);
        const Eigen::Vector2d shift = runs[std::size_t(s.layer)].shift;
        tracks.push_back(
            {a + s.from * (b - a) + shift, a + s.to * (b - a) + shift, double(s.weight)});
    });
    flush();
    t = t1;
    if (dose.i1 < dose.i0) return {};
    // Consume the doses from the columns' tops; remember which columns moved and how far.
    struct Change {
        std::size_t c;
        float lo, hi;
    };
    const int j0 = dose.j0, j1 = dose.j1, i0 = dose.i0, i1 = dose.i1;
    std::vector<std::vector<Change>> changes(static_cast<std::size_t>(threads));
    std::vector<double> gone(static_cast<std::size_t>(threads), 0.0);
    laser_detail::parallel_chunks_indexed(
        std::size_t(j1 - j0 + 1), threads, [&](std::size_t jb, std::size_t je, std::size_t chunk) {
            const ColumnGrid& g = cols.grid;
            for (std::size_t jj = jb; jj < je; ++jj) {
                const int j = j0 + int(jj);
                for (int i = i0; i <= i1; ++i) {
                    const std::size_t c = g.index(i, j);
                    const float de = dose.enamel[c], dd = dose.dentine[c];
                    if (!(de > 0) && !(dd > 0)) continue;
                    dose.enamel[c] = dose.dentine[c] = 0.0f;
                    if (cols.empty(c)) continue;
                    const float before = cols.top(c);
                    const double r = cols.consume(c, de, dd);
                    if (!(r > 0)) continue;
                    gone[chunk] += r;
                    const float after =
                        cols.empty(c) ? cols.segments[cols.offset[c + 1] - 1].bottom : cols.top(c);
                    changes[chunk].push_back({c, after, before});
                }
            }
        });
    dose.i0 = dose.j0 = std::numeric_limits<int>::max();
    dose.i1 = dose.j1 = -1;
    const double area = cols.grid.pitch * cols.grid.pitch;
    for (std::size_t k = 0; k < changes.size(); ++k) {
        removed += gone[k] * area;
        for (const Change& ch : changes[k]) mark_dirty(ch.c, ch.lo, ch.hi);
    }
    return {};
}

Result<void> AblationSimulator::advance_to(double t_s, const Progress& progress) {
    return impl_->step_to(t_s, progress);
}

Result<void> AblationSimulator::advance_passes(int passes, const Progress& progress) {
    if (passes < 0)
        return Error{ErrorCode::InvalidInput,
                     "ablation: cannot advance by a negative number of passes"};
    const PathSchedule& s = impl_->schedule;
    if (s.num_layers() == 0) return {};
    const PathSchedule::Position at = s.locate(impl_->t);
    if (at.finished) return {};
    int l = at.layer, k = at.pass;
    // Before a layer's start (during its layer change) the next pass is its first.
    if (impl_->t < s.layer_start_s(l)) k = 0;
    for (int n = 0; n < passes; ++n) {
        ++k;
        if (k > impl_->path->layers[std::size_t(l)].passes) {
            if (l + 1 >= s.num_layers()) return impl_->step_to(s.total_s(), progress);
            ++l;
            k = 1;
        }
    }
    return impl_->step_to(k == 0 ? s.layer_start_s(l) : s.pass_start_s(l, k), progress);
}

Result<void> AblationSimulator::advance_layers(int layers, const Progress& progress) {
    if (layers < 0)
        return Error{ErrorCode::InvalidInput,
                     "ablation: cannot advance by a negative number of layers"};
    const PathSchedule& s = impl_->schedule;
    if (s.num_layers() == 0) return {};
    const PathSchedule::Position at = s.locate(impl_->t);
    if (at.finished) return {};
    int l = at.layer + layers;
    if (impl_->t < s.layer_start_s(at.layer) && layers > 0) --l;  // in the change before at.layer
    if (l >= s.num_layers()) return impl_->step_to(s.total_s(), progress);
    return impl_->step_to(s.layer_start_s(l), progress);
}

Result<void> AblationSimulator::run(const Progress& progress) {
    const PathSchedule& s = impl_->schedule;
    for (int l = 0; l < s.num_layers(); ++l) {
        if (s.layer_end_s(l) <= impl_->t) continue;
        progress.report(double(l) / std::max(1, s.num_layers()), "ablating layers");
        if (auto ok = impl_->step_to(s.layer_end_s(l), progress); !ok) return ok;
    }
    if (auto ok = impl_->step_to(s.total_s(), progress); !ok) return ok;
    progress.report(1.0, "ablated");
    return {};
}

// =============================================================================================
// [SECTION] Surface
// =============================================================================================

namespace {

/// Signed vertical distance (positive inside material) from z to the intervals, clamped.
float vertical_distance(const Intervals& iv, double z, double clamp) {
    double best = clamp;
    bool inside = false;
    for (const auto& [top, bot] : iv) {
        if (z <= top && z >= bot) {
            inside = true;
            best = std::min({best, double(top) - z, z - double(bot)});
            break;
        }
        best = std::min({best, std::abs(z - double(top)), std::abs(z - double(bot))});
    }
    return float(inside ? best : -best);
}

}  // namespace

bool AblationSimulator::Impl::brick_has_surface(int bi, int bj, int bk) const {
    const double lo = z0 + double(bk * B) * G, hi = z0 + double(std::min(NK - 1, (bk + 1) * B)) * G;
    int state = -1;  // 0 all outside, 1 all inside
    Intervals iv;
    for (int J = bj * B; J <= std::min(NJ - 1, (bj + 1) * B); ++J)
        for (int I = bi * B; I <= std::min(NI - 1, (bi + 1) * B); ++I) {
            const std::size_t c = cols.grid.index(I * m, J * m);
            live_intervals(cols, c, iv);
            int s = 0;
            for (const auto& [top, bot] : iv) {
                if (top >= lo && top <= hi) return true;  // a crossing inside the brick
                if (bot >= lo && bot <= hi) return true;
                if (top > hi && bot < lo) s = 1;
            }
            if (state >= 0 && s != state) return true;
            state = s;
        }
    return false;
}

MeshArrays AblationSimulator::Impl::brick_mesh(const BrickKey& b) const {
    MeshArrays none;
    if (b.i < 0 || b.j < 0 || b.k < 0 || b.i >= nbi || b.j >= nbj || b.k >= nbk) return none;
    const int I0 = b.i * B, J0 = b.j * B, K0 = b.k * B;
    const int nI = std::min(NI - 1, I0 + B) - I0 + 1, nJ = std::min(NJ - 1, J0 + B) - J0 + 1,
              nK = std::min(NK - 1, K0 + B) - K0 + 1;
    if (nI < 2 || nJ < 2 || nK < 2) return none;
    std::vector<float> values(std::size_t(nI) * std::size_t(nJ) * std::size_t(nK));
    Intervals iv;
    const float min_abs = float(1e-3 * G);
    bool pos = false, neg = false;
    for (int J = 0; J < nJ; ++J)
        for (int I = 0; I < nI; ++I) {
            live_intervals(cols, cols.grid.index((I0 + I) * m, (J0 + J) * m), iv);
            for (int K = 0; K < nK; ++K) {
                float v = vertical_distance(iv, z0 + double(K0 + K) * G, 2 * G);
                // Never (nearly) zero at a lattice point: a crossing then lies at least ~1e-4
                // of an edge from its ends, so surface() can name its lattice edge from the
                // position (a vertex exactly on a lattice point has no largest fraction, and
                // crossings of different edges would share a key). A guard, not an observed
                // failure; it moves the surface by at most a thousandth of a voxel.
                if (std::abs(v) < min_abs) v = v < 0 ? -min_abs : min_abs;
                values[std::size_t(I) +
                       std::size_t(nI) * (std::size_t(J) + std::size_t(nJ) * std::size_t(K))] = v;
                (v >= 0 ? pos : neg) = true;
            }
        }
    if (!pos || !neg) return none;
    VoxelGrid grid;
    grid.dims = {nI, nJ, nK};
    grid.spacing_mm = Eigen::Vector3d::Constant(G);
    grid.direction.col(0) = frame.u;
    grid.direction.col(1) = frame.v;
    grid.direction.col(2) = frame.w;
    grid.origin_mm = frame.to_world(cols.grid.a(I0 * m), cols.grid.b(J0 * m), z0 + double(K0) * G);
    IsoSurfaceOptions iso;
    iso.close_at_border = false;
    iso.threads = 1;
    auto mesh = extract_iso_surface(grid, values, 0.0, iso);
    return mesh ? std::move(*mesh) : none;
}

std::vector<BrickKey> AblationSimulator::take_dirty_bricks() {
    Impl& im = *impl_;
    std::vector<BrickKey> out;
    for (int k = 0; k < im.nbk; ++k)
        for (int j = 0; j < im.nbj; ++j)
            for (int i = 0; i < im.nbi; ++i) {
                std::uint8_t& d = im.dirty[im.brick_index(i, j, k)];
                if (!im.listed_all ? im.brick_has_surface(i, j, k) : d != 0)
                    out.push_back({i, j, k});
                d = 0;
            }
    im.listed_all = true;
    return out;
}

MeshArrays AblationSimulator::brick_surface(const BrickKey& brick) const {
    return impl_->brick_mesh(brick);
}

std::optional<Eigen::Vector3d> AblationSimulator::surface_along_beam(
    const Eigen::Vector3d& point) const {
    const Impl& im = *impl_;
    if (!point.allFinite()) return std::nullopt;
    const Eigen::Vector3d f = im.frame.to_frame(point);
    const ColumnGrid& g = im.cols.grid;
    const int i = int(std::lround((f.x() - g.a0) / g.pitch)),
              j = int(std::lround((f.y() - g.b0) / g.pitch));
    if (i < 0 || j < 0 || i >= g.na || j >= g.nb) return std::nullopt;
    const std::size_t c = g.index(i, j);
    if (im.cols.empty(c)) return std::nullopt;
    return im.frame.to_world(g.a(i), g.b(j), im.cols.top(c));
}

Result<MeshArrays> AblationSimulator::surface(const Progress& progress,
                                              ComponentDrop* specks) const {
    const Impl& im = *impl_;
    std::vector<BrickKey> bricks;
    for (int k = 0; k < im.nbk; ++k)
        for (int j = 0; j < im.nbj; ++j)
            for (int i = 0; i < im.nbi; ++i)
                if (im.brick_has_surface(i, j, k)) bricks.push_back({i, j, k});
    std::vector<MeshArrays> parts(bricks.size());
    laser_detail::parallel_chunks(bricks.size(), im.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t q = b; q < e; ++q) parts[q] = im.brick_mesh(bricks[q]);
    });
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "cancelled"};
    // Weld the bricks: a vertex lies on one edge of the global lattice, which names it.
    const Eigen::Vector3d origin = im.frame.to_world(im.cols.grid.a(0), im.cols.grid.b(0), im.z0);
    MeshArrays out;
    std::unordered_map<std::uint64_t, std::uint32_t> index;
    std::size_t total = 0;
    for (const MeshArrays& p : parts) total += p.positions.size();
    index.reserve(total / 2 + 16);
    std::vector<std::uint32_t> remap;
    for (const MeshArrays& p : parts) {
        remap.resize(p.positions.size());
        for (std::size_t v = 0; v < p.positions.size(); ++v) {
            const Eigen::Vector3d d = p.positions[v] - origin;
            const Eigen::Vector3d q(d.dot(im.frame.u) / im.G, d.dot(im.frame.v) / im.G,
                                    d.dot(im.frame.w) / im.G);
            int axis = 0;
            double frac = -1;
            for (int a = 0; a < 3; ++a) {
                const double f = std::abs(q[a] - std::round(q[a]));
                if (f > frac) {
                    frac = f;
                    axis = a;
                }
            }
            std::uint64_t key = std::uint64_t(axis);
            for (int a = 0; a < 3; ++a) {
                const std::int64_t cell =
                    a == axis ? std::int64_t(std::floor(q[a])) : std::int64_t(std::llround(q[a]));
                // 2 bits of axis, then 20 bits per coordinate (a million cells a side): 62
                // bits. (21 bits each overflowed, and a z-edge's vertex welded onto the x-edge
                // vertex of the same cell: edges of four faces where the surface is rough.)
                key = (key << 20) | (std::uint64_t(cell + 524288) & 0xFFFFFu);
            }
            const auto [it, fresh] = index.try_emplace(key, std::uint32_t(out.positions.size()));
            if (fresh) out.positions.push_back(p.positions[v]);
            remap[v] = it->second;
        }
        for (const auto& t : p.triangles) {
            const std::array<std::uint32_t, 3> tri{remap[t[0]], remap[t[1]], remap[t[2]]};
            if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
            out.triangles.push_back(tri);
        }
    }
    // Two sheets that touch at one lattice vertex get a vertex each (else OpenMesh drops faces
    // there and the mesh opens), and specks cut loose from the tooth go: slivers a column keeps
    // between grooves, floating in the dexel model, which in the mouth the plume carries away.
    split_nonmanifold_vertices(out, /*separation_mm=*/1e-4);  // 0.1 um: 1/200 of a voxel
    const ComponentDrop drop = keep_large_components(out, kSpeckVolumeFraction);
    if (specks) *specks = drop;
    return out;
}

// =============================================================================================
// [SECTION] Metrics against the design
// =============================================================================================

namespace {

struct Piece {
    float top, bottom;
    bool touches;  ///< an end lies on the other set's boundary
};

/// A \ B for interval lists (top first); `touches` when a piece ends on a boundary of B.
void subtract(const Intervals& A, const Intervals& Bv, std::vector<Piece>& out) {
    out.clear();
    for (const auto& [at, ab] : A) {
        float cur = at;
        bool cur_touch = false;
        for (const auto& [bt, bb] : Bv) {
            if (bb >= cur) continue;
            if (bt <= ab) break;
            if (bt < cur) out.push_back({cur, std::max(bt, ab), cur_touch || bt > ab});
            cur = std::min(cur, bb);
            cur_touch = true;
            if (cur <= ab) break;
        }
        if (cur > ab) out.push_back({cur, ab, cur_touch});
    }
}

void intersect(const Intervals& A, const Intervals& Bv, Intervals& out) {
    out.clear();
    for (const auto& [at, ab] : A)
        for (const auto& [bt, bb] : Bv) {
            const float hi = std::min(at, bt), lo = std::max(ab, bb);
            if (hi > lo) out.push_back({hi, lo});
        }
    std::sort(out.begin(), out.end(),
              [](const auto& x, const auto& y) { return x.first > y.first; });
}

}  // namespace

Result<AblationMetrics> AblationSimulator::compare(const TriMesh& design) const {
    const Impl& im = *impl_;
    const MeshArrays soup = to_arrays(design);
    if (soup.triangles.empty())
        return Error{ErrorCode::InvalidInput, "ablation: the design mesh has no triangles"};
    for (const auto& p : soup.positions)
        if (!p.allFinite())
            return Error{ErrorCode::InvalidInput, "ablation: a design vertex is not finite"};
    auto P = laser_detail::cast_columns(soup, im.frame, im.cols.grid);
    if (!P) return P.error();
    const ColumnGrid& g = im.cols.grid;
    struct Candidate {
        float bound;
        Eigen::Vector3d point;
        float cap;  ///< the value cannot exceed this (a floating piece's own thickness)
    };
    struct Acc {
        double residual = 0, over = 0, design_removal = 0;
        std::vector<Candidate> res, edge, ovr;
        /// Per floor column, the result's surface above the design (mm; < 0: cut into it).
        std::vector<float> floor_d;
    };
    // A floor column: its first design surface faces the beam within 30°, its slope taken per
    // axis by central difference, or from the flatter side across a step (at the foot of a wall
    // or on a floor's edge the column's own surface is the floor: the step is its neighbour's).
    const double max_slope = 0.5773502691896258;  // tan 30°
    const auto design_top = [&](int i, int j) {
        if (i < 0 || j < 0 || i >= g.na || j >= g.nb)
            return std::numeric_limits<double>::quiet_NaN();
        const std::size_t c = g.index(i, j);
        return P->count(c) ? double(P->top(c, 0)) : std::numeric_limits<double>::quiet_NaN();
    };
    const auto on_floor = [&](int i, int j) {
        const double h = design_top(i, j);
        const auto flatter = [&](double lo, double hi) {  // NaN where neither side has design
            const double dl = std::abs(lo - h), dh = std::abs(hi - h);
            if (dl <= 2 * g.pitch && dh <= 2 * g.pitch) return 0.5 * std::abs(hi - lo);
            return std::fmin(dl, dh);
        };
        const double gx = flatter(design_top(i - 1, j), design_top(i + 1, j));
        const double gy = flatter(design_top(i, j - 1), design_top(i, j + 1));
        return std::sqrt(gx * gx + gy * gy) <= max_slope * g.pitch;
    };
    std::vector<Acc> acc(static_cast<std::size_t>(im.threads));
    laser_detail::parallel_chunks_indexed(
        std::size_t(g.nb), im.threads, [&](std::size_t jb, std::size_t je, std::size_t chunk) {
            Acc& a = acc[chunk];
            Intervals live, orig, des, kept;
            std::vector<Piece> pieces;
            for (std::size_t j = jb; j < je; ++j)
                for (int i = 0; i < g.na; ++i) {
                    const std::size_t c = g.index(i, int(j));
                    if (im.cols.offset[c] == im.cols.offset[c + 1]) continue;
                    live_intervals(im.cols, c, live);
                    original_intervals(im.cols, c, orig);
                    des.clear();
                    for (std::uint32_t k = 0; k < P->count(c); ++k)
                        des.push_back({P->top(c, k), P->bottom(c, k)});
                    const auto at = [&](float h) {
                        return im.frame.to_world(g.a(i), g.b(int(j)), h);
                    };
                    // A neighbouring column without original material at height h: this column is
                    // on the original's outer surface there.
                    const auto on_outer_surface = [&](int ci, int cj, float h) {
                        static constexpr int kN[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
                        for (const auto& d : kN) {
                            const int ni = ci + d[0], nj = cj + d[1];
                            if (ni < 0 || nj < 0 || ni >= g.na || nj >= g.nb) return true;
                            const std::size_t nc = g.index(ni, nj);
                            bool inside = false;
                            for (std::uint32_t s = im.cols.offset[nc];
                                 s < im.cols.offset[nc + 1] && !inside; ++s)
                                inside =
                                    im.cols.segments[s].top >= h && im.cols.segments[s].bottom <= h;
                            if (!inside) return true;
                        }
                        return false;
                    };
                    // Residual: material still there outside the design.
                    subtract(live, des, pieces);
                    for (const Piece& p : pieces) {
                        const double th = double(p.top) - double(p.bottom);
                        a.residual += th;
                        if (th > 1e-6) {
                            // Its thickness: the distance of its far end from the design,
                            // which a piece sitting on the design bounds by its own length; a
                            // piece clear of the design (the last skin of a bulge's underside) is
                            // as thick as it is long.
                            const float inf = std::numeric_limits<float>::infinity();
                            std::vector<Candidate>& into =
                                on_outer_surface(i, int(j), p.top) ? a.edge : a.res;
                            into.push_back({float(th), at(p.top), p.touches ? inf : float(th)});
                            into.push_back({float(th), at(p.bottom), p.touches ? inf : float(th)});
                        }
                    }
                    // What the design removes at all.
                    subtract(orig, des, pieces);
                    for (const Piece& p : pieces)
                        a.design_removal += double(p.top) - double(p.bottom);
                    // On a floor the design cuts (material above its first surface): where the
                    // result's surface stands against it along the beam.
                    if (!des.empty() && !orig.empty() && orig.front().first > des.front().first &&
                        on_floor(i, int(j))) {
                        const double floor_h = des.front().first;
                        // Nothing left in the column: cut through the whole design there.
                        const double d = live.empty() ? des.back().second - floor_h
                                                      : double(live.front().first) - floor_h;
                        a.floor_d.push_back(float(d));
                    }
                    // Over-ablation: design material (inside the original) no longer there.
                    intersect(orig, des, kept);
                    subtract(kept, live, pieces);
                    for (const Piece& p : pieces) {
                        const double th = double(p.top) - double(p.bottom);
                        a.over += th;
                        // Its deepest point is where the result's surface is: the piece's bottom.
                        if (th > 1e-6)
                            a.ovr.push_back(
                                {float(th), at(p.bottom), std::numeric_limits<float>::infinity()});
                    }
                }
        });
    AblationMetrics out;
    const double area = g.pitch * g.pitch;
    std::vector<Candidate> res, edge, ovr;
    for (Acc& a : acc) {
        out.residual.volume_mm3 += a.residual * area;
        out.over_ablation.volume_mm3 += a.over * area;
        out.design_removal_mm3 += a.design_removal * area;
        res.insert(res.end(), a.res.begin(), a.res.end());
        edge.insert(edge.end(), a.edge.begin(), a.edge.end());
        ovr.insert(ovr.end(), a.ovr.begin(), a.ovr.end());
    }
    out.removed_mm3 = im.removed;
    {
        std::vector<float> d;
        for (const Acc& a : acc) d.insert(d.end(), a.floor_d.begin(), a.floor_d.end());
        FloorDeviation& fl = out.floors;
        const LaserPath& path = *im.path;
        fl.residual_tolerance_mm = path.laser.layer_step_mm;
        fl.over_tolerance_mm =
            std::max(track_profile(path.laser, path.material.enamel).pass_depth_mm,
                     track_profile(path.laser, path.material.dentine).pass_depth_mm);
        fl.area_mm2 = double(d.size()) * area;
        if (!d.empty()) {
            const auto share = [&](auto beyond) {
                return double(std::count_if(d.begin(), d.end(), beyond)) / double(d.size());
            };
            fl.residual_beyond =
                share([&](float x) { return double(x) > fl.residual_tolerance_mm; });
            fl.over_beyond = share([&](float x) { return -double(x) > fl.over_tolerance_mm; });
            // The 99th percentiles of max(0, d) and of max(0, -d): max(0, ±x) keeps (reverses)
            // the order, so they come from d's values at rank k from the bottom and from the top.
            const auto k = std::ptrdiff_t(0.99 * double(d.size() - 1));
            std::nth_element(d.begin(), d.begin() + k, d.end());
            fl.residual_p99_mm = std::max(0.0, double(d[std::size_t(k)]));
            const auto top_k = std::ptrdiff_t(d.size() - 1) - k;
            std::nth_element(d.begin(), d.begin() + top_k, d.end());
            fl.over_p99_mm = std::max(0.0, -double(d[std::size_t(top_k)]));
        }
    }
    // Exact distances to the design's surface, largest vertical bound first, until the bound
    // cannot beat the best found (the vertical thickness bounds the distance from above).
    const TriangleBvh bvh(soup);
    const auto worst = [&](std::vector<Candidate>& cand, Deviation& dev) {
        std::sort(cand.begin(), cand.end(),
                  [](const Candidate& x, const Candidate& y) { return x.bound > y.bound; });
        for (const Candidate& cnd : cand) {
            if (double(cnd.bound) <= dev.max_mm) break;
            const auto cp = bvh.closest_point(cnd.point);
            const double value = cp ? std::min(cp->distance, double(cnd.cap)) : 0.0;
            if (value > dev.max_mm) {
                dev.max_mm = value;
                dev.where = cnd.point;
            }
        }
    };
    worst(res, out.residual);
    worst(edge, out.edge_residual);
    worst(ovr, out.over_ablation);
    return out;
}

// =============================================================================================
// [SECTION] One-off run and REPORT.json
// =============================================================================================

Result<AblationResult> simulate_ablation(const TriMesh& tooth, const LaserPath& path,
                                         const AblationOptions& options, const TriMesh* design,
                                         const TriMesh* enamel, Report* report,
                                         const Progress& progress) {
    auto sim = AblationSimulator::create(tooth, std::make_shared<const LaserPath>(path), options,
                                         enamel, report, progress);
    if (!sim) return sim.error();
    AblationResult out;
    if (options.initial_surface) {
        auto initial = sim->surface(progress);
        if (!initial) return initial.error();
        out.initial_surface = std::move(*initial);
    }
    if (auto ok = sim->run(progress); !ok) return ok.error();
    ComponentDrop specks;
    auto surface = sim->surface(progress, &specks);
    if (!surface) return surface.error();
    out.surface = std::move(*surface);
    out.specks_removed = specks.dropped;
    out.specks_mm3 = specks.dropped_volume_mm3;
    if (design) {
        auto metrics = sim->compare(*design);
        if (!metrics) return metrics.error();
        out.metrics = *metrics;
    }
    out.removed_mm3 = sim->removed_mm3();
    const PathTotals totals = summarize_path(path);
    out.time_s = totals.time_s;
    out.pulses = totals.pulses;
    out.voxel_mm = sim->voxel_mm();
    out.mesh_voxel_mm = sim->mesh_voxel_mm();
    out.noise = options.noise;
    return out;
}

std::string ablation_report_to_json(const AblationResult& r) {
    std::ostringstream o;
    o.precision(9);
    const auto vec = [&](const Eigen::Vector3d& v) {
        o << "[" << v.x() << "," << v.y() << "," << v.z() << "]";
    };
    const auto dev = [&](const char* name, const Deviation& d) {
        o << "\"" << name << "\":{\"volume_mm3\":" << d.volume_mm3 << ",\"max_mm\":" << d.max_mm
          << ",\"where\":";
        vec(d.where);
        o << "}";
    };
    o << "{\"removed_mm3\":" << r.removed_mm3 << ",";
    if (r.metrics) {
        dev("residual", r.metrics->residual);
        o << ",";
        dev("edge_residual", r.metrics->edge_residual);
        o << ",";
        dev("over_ablation", r.metrics->over_ablation);
        const FloorDeviation& fl = r.metrics->floors;
        o << ",\"floors\":{\"area_mm2\":" << fl.area_mm2
          << ",\"residual_tolerance_mm\":" << fl.residual_tolerance_mm
          << ",\"residual_beyond\":" << fl.residual_beyond
          << ",\"residual_p99_mm\":" << fl.residual_p99_mm
          << ",\"over_tolerance_mm\":" << fl.over_tolerance_mm
          << ",\"over_beyond\":" << fl.over_beyond << ",\"over_p99_mm\":" << fl.over_p99_mm << "}";
        o << ",\"design_removal_mm3\":" << r.metrics->design_removal_mm3 << ",";
    } else {
        o << "\"residual\":null,\"over_ablation\":null,";
    }
    o << "\"specks_removed\":" << r.specks_removed << ",\"specks_mm3\":" << r.specks_mm3 << ",";
    o << "\"time_s\":" << r.time_s << ",\"pulses\":" << r.pulses << ",\"voxel_mm\":" << r.voxel_mm
      << ",\"noise\":";
    if (r.noise)
        o << "{\"position_sigma_mm\":" << r.noise->position_sigma_mm
          << ",\"focus_sigma_mm\":" << r.noise->focus_sigma_mm << ",\"seed\":" << r.noise->seed
          << "}";
    else
        o << "null";
    o << "}\n";
    return o.str();
}

}  // namespace crownprep::geo
