#pragma once
// Internal to geometry/laser: the tooth as columns (dexels) along the beam, shared by the planner
// and the simulator.
//
// A column is a line parallel to the beam through the centre of a cell of a regular grid in the
// plane perpendicular to it. Along it a closed mesh is a list of intervals (parity of the
// crossings), and the tooth a list of segments labelled enamel or dentine. Ablation is a dose
// per column (the depth it would remove in enamel and in dentine), consumed from the top down:
// the beam meets the first material of the column, so a column's top is what the beam sees.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/laser/tissue_ablation.h"

namespace crownprep::geo::laser_detail {

/// Orthonormal frame of the beam: w points towards the source (against the beam), u and v span
/// the focal planes. Heights are along w.
struct BeamFrame {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY(),
                    w = Eigen::Vector3d::UnitZ();

    Eigen::Vector3d to_frame(const Eigen::Vector3d& p) const {
        const Eigen::Vector3d d = p - origin;
        return {d.dot(u), d.dot(v), d.dot(w)};
    }
    Eigen::Vector3d to_world(double a, double b, double h) const {
        return origin + a * u + b * v + h * w;
    }
};

/// Frame with w = -beam_direction (normalised) and a deterministic u.
BeamFrame make_frame(const Eigen::Vector3d& beam_direction, const Eigen::Vector3d& origin);

/// Column centres (a0 + i·pitch, b0 + j·pitch), i < na, j < nb; index = i + na·j.
struct ColumnGrid {
    double a0 = 0.0, b0 = 0.0, pitch = 0.02;
    int na = 0, nb = 0;

    std::size_t size() const { return std::size_t(na) * std::size_t(nb); }
    std::size_t index(int i, int j) const {
        return std::size_t(i) + std::size_t(na) * std::size_t(j);
    }
    double a(int i) const { return a0 + i * pitch; }
    double b(int j) const { return b0 + j * pitch; }
};

/// A grid of `pitch` covering [lo, hi] (frame a, b) plus `margin` on every side.
/// Errors: InvalidInput (more than `max_columns` columns, bad pitch).
[[nodiscard]] Result<ColumnGrid> grid_covering(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                               double pitch, double margin,
                                               std::size_t max_columns = std::size_t(1) << 27);

/// The frame-coordinate bounding box of a mesh's vertices (x = a, y = b, z = h).
BoundingBox frame_bounds(const MeshArrays& mesh, const BeamFrame& frame);

/// Intervals of a closed mesh along every column, top first: column c holds the pairs
/// (z[2k], z[2k+1]) = (top, bottom) for k in [offset[c], offset[c+1]).
struct ColumnIntervals {
    std::vector<std::uint32_t> offset;  ///< size() + 1
    std::vector<float> z;               ///< 2 per interval, heights along w (mm)
    std::size_t odd_columns = 0;  ///< columns with an odd crossing count (their lowest dropped)

    std::uint32_t count(std::size_t c) const { return offset[c + 1] - offset[c]; }
    float top(std::size_t c, std::uint32_t k) const { return z[2 * (offset[c] + k)]; }
    float bottom(std::size_t c, std::uint32_t k) const { return z[2 * (offset[c] + k) + 1]; }
};

/// Casts every column against the mesh (parity of crossings; a canonical edge function and a
/// tie-break rule count shared edges and vertices once). Errors: InvalidInput (non-finite
/// vertex), Cancelled.
[[nodiscard]] Result<ColumnIntervals> cast_columns(const MeshArrays& mesh, const BeamFrame& frame,
                                                   const ColumnGrid& grid,
                                                   const Progress& progress = {});

/// One segment of tooth material in a column.
struct Segment {
    float top = 0.0f, bottom = 0.0f;
    Tissue tissue = Tissue::Dentine;
};

/// The tooth as material columns, with a live top per column that ablation lowers.
class MaterialColumns {
  public:
    MaterialColumns() = default;

    ColumnGrid grid;
    std::vector<std::uint32_t> offset;  ///< size() + 1 into segments, top first
    std::vector<Segment> segments;
    std::vector<std::uint32_t> cursor;  ///< first live segment per column
    std::vector<float> live_top;        ///< top of that segment (<= its original top)

    bool empty(std::size_t c) const { return cursor[c] >= offset[c + 1]; }
    /// Current top height, or -infinity for an empty column.
    float top(std::size_t c) const {
        return empty(c) ? -std::numeric_limits<float>::infinity() : live_top[c];
    }
    /// Passes of depth (pass_e, pass_d) that remove what lies above `target` (mm).
    double passes_to(std::size_t c, double target, double pass_e, double pass_d) const;
    /// Material thickness above `target` (mm).
    double thickness_above(std::size_t c, double target) const;
    /// Removes a dose (depths it would remove in enamel / dentine) from the top down; returns
    /// the thickness removed (mm).
    double consume(std::size_t c, double dose_e, double dose_d);
    /// Remaining material thickness of the column (mm).
    double remaining(std::size_t c) const;
    /// Every column untouched: its cursor on its first segment, its live top that one's top
    /// (after `segments` and `offset` were built or rebuilt).
    void reset_live();
};

/// Appends `seg` to the column whose segments start at `first` in `out`: dropped when empty,
/// merged into the last one when that is the same tissue and ends where `seg` begins.
void append_segment(std::vector<Segment>& out, std::size_t first, const Segment& seg);

/// How enamel is told from dentine: the enamel mesh's parity inside, or else a fixed thickness
/// from the tooth's surface (a dentine core extracted from a signed distance field).
struct TissueSource {
    const MeshArrays* enamel = nullptr;  ///< closed: its inside is enamel
    double enamel_thickness_mm = 1.5;    ///< used without a mesh
    /// Without a mesh: dentine_core(tooth, frame, enamel_thickness_mm, ...) when the caller has
    /// computed it already (e.g. concurrently with other work); else it is computed here.
    const MeshArrays* core = nullptr;
    /// Heights (frame, mm) outside which the tissue does not matter (the core is only computed
    /// there; below it everything is dentine, above it enamel near the surface).
    double h_min = -std::numeric_limits<double>::infinity();
    double h_max = std::numeric_limits<double>::infinity();
};

/// Builds material columns of `tooth` on `grid`. Errors: those of cast_columns, InvalidInput.
/// `tooth_mesh` is the same tooth as a TriMesh (for the signed distance field of the core);
/// `tooth_columns`, when the caller has it, is cast_columns(tooth, frame, grid) (not cast again).
[[nodiscard]] Result<MaterialColumns> build_material_columns(
    const MeshArrays& tooth, const TriMesh* tooth_mesh, const BeamFrame& frame,
    const ColumnGrid& grid, const TissueSource& tissue, Report* report = nullptr,
    const Progress& progress = {}, const ColumnIntervals* tooth_columns = nullptr);

/// The dentine core of `tooth`: {p : distance to the surface > thickness} as a closed mesh, from
/// a signed distance field on a grid aligned with `frame` covering heights [h_min, h_max]; empty
/// when the tooth is thinner than that. Errors: as signed_distance_field.
[[nodiscard]] Result<MeshArrays> dentine_core(const TriMesh& tooth, const BeamFrame& frame,
                                              double thickness_mm, double h_min, double h_max);

/// Per-column dose accumulators and the track rasterizer.
struct DoseField {
    std::vector<float> enamel, dentine;  ///< depth (mm) each column would lose
    /// Bounding rectangle of columns touched since clear() (inclusive); empty when i1 < i0.
    int i0 = std::numeric_limits<int>::max(), i1 = -1, j0 = std::numeric_limits<int>::max(),
        j1 = -1;

    void reset(std::size_t n) {
        enamel.assign(n, 0.0f);
        dentine.assign(n, 0.0f);
        i0 = j0 = std::numeric_limits<int>::max();
        i1 = j1 = -1;
    }
};

/// A track segment in frame (a, b) coordinates, applied `weight` times, with the profiles of
/// the two tissues (those may differ in radius).
struct Track {
    Eigen::Vector2d from, to;
    double weight = 1.0;
};

/// Adds the tracks' depths to the dose of every column they reach, for rows [row0, row1).
void rasterize_tracks(const ColumnGrid& grid, const std::vector<Track>& tracks,
                      const TrackProfile& enamel, const TrackProfile& dentine, DoseField& dose,
                      int row0, int row1);

/// rasterize_tracks over all rows split among `threads` workers (each owns a band of rows).
void rasterize_tracks_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                               const TrackProfile& enamel, const TrackProfile& dentine,
                               DoseField& dose, int threads);

/// One groove profile's depth in passes (depth / profile.pass_depth_mm) into dose.enamel.
void rasterize_passes_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                               const TrackProfile& profile, DoseField& dose, int threads);

/// The planner's model of a pass: tracks of one pass each as a tent of half-width `spacing`
/// across (a lattice of lines spaced `spacing` sums to exactly one pass, free of the ripple the
/// Gaussian grooves leave, which interlaced hatching cancels anyway) with linear ramps of width
/// `spacing` at the ends; in passes, into dose.enamel.
void rasterize_tent_parallel(const ColumnGrid& grid, const std::vector<Track>& tracks,
                             double spacing, DoseField& dose, int threads);

/// Number of worker threads for `requested` (0: hardware concurrency, at least 1).
int worker_count(int requested);

/// Runs f(begin, end) over [0, n) split in `threads` contiguous chunks.
template <class F>
void parallel_chunks(std::size_t n, int threads, F&& f);

}  // namespace crownprep::geo::laser_detail

#include "geometry/laser/detail/parallel.h"
