#pragma once
// Ablation simulation (stage 12): the tooth loses material pass by pass along a LaserPath.
//
// Representation: dexels along the beam. The tooth is a grid of columns parallel to the job's
// beam direction (pitch voxel_mm, 10-20 um); each column holds its material as segments
// (enamel or dentine) with exact heights, and the beam meets the topmost material of its
// column. Each marked segment of the path removes a groove: the continuous line of Gaussian-beam
// craters of the log law (tissue_ablation.h), of the depth each tissue gives, applied to every
// column within the groove's radius and consumed from the column's top down (through enamel into
// dentine at their own rates). Error: heights are exact to float rounding (1 nm); across the beam
// the surface is known at the column pitch, so a wall is placed to half a pitch and a groove's
// profile is sampled at the pitch. Incidence angle on steep walls, debris and heat are not
// modelled; the beam radius and fluence follow the focus error of a perturbed robot.
//
// Memory: ~12 bytes per column plus ~9 per material segment: a molar at 10 um is about 30 MB.
// Speed: a layer's complete passes are applied as one weighted groove per polyline.
//
// The simulator is steppable (advance to a time of the job, by passes, by layers) and tells
// which part of the surface changed: the surface is cut into bricks (brick_cells mesh cells a
// side) and each step marks the bricks whose columns moved, so a window re-extracts only those
// (marching cubes over the brick's column heights).

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/laser/laser_path.h"
#include "geometry/laser/path_schedule.h"
#include "geometry/mesh_ops/manifold_repair.h"

namespace crownprep::geo {

namespace laser_detail {
class MaterialColumns;
struct BeamFrame;
}  // namespace laser_detail

/// A component of the result under this fraction of the largest one's volume is a speck: the
/// tooth is hundreds of mm³, a speck a few thousandths; a pulp chamber's wall (a few percent)
/// stays.
inline constexpr double kSpeckVolumeFraction = 1e-3;

/// A robot that does not hold its position exactly: per layer, the focal plane is shifted
/// laterally (each axis Gaussian, position_sigma_mm) and along the beam (focus_sigma_mm).
/// Defaults from the published robot's shape error, 0.05-0.17 mm (Yuan et al. 2016): the
/// lateral 0.05 mm, the focus 0.1 mm (their occlusal depth error was 0.097 mm). A focus error
/// only changes the fluence (the Rayleigh range is 1.07 mm), so depth barely follows it.
struct RobotNoise {
    double position_sigma_mm = 0.05;
    double focus_sigma_mm = 0.10;
    std::uint64_t seed = 1;
};

struct AblationOptions {
    double voxel_mm = 0.02;  ///< dexel pitch across the beam (mm), in [0.002, 0.2]
    /// Pitch of the result mesh (mm), rounded to a multiple of voxel_mm; 0: twice the voxel,
    /// at least 0.03 mm.
    double mesh_voxel_mm = 0.0;
    int brick_cells = 16;             ///< mesh cells per brick side (changed-region granularity)
    std::optional<RobotNoise> noise;  ///< none: the ideal robot
    int threads = 0;                  ///< 0: all cores
    /// simulate_ablation also returns the tooth as the simulator holds it before the first pass
    /// (AblationResult::initial_surface): the evaluator's "before" for the result, the same
    /// lattice, so the untouched root of the two meshes is the same surface.
    bool initial_surface = false;
};

/// A brick of the result's surface (indices into the brick grid).
struct BrickKey {
    int i = 0, j = 0, k = 0;
    bool operator==(const BrickKey&) const = default;
};

/// Material the design removes that is still there, or design material that is gone.
struct Deviation {
    double volume_mm3 = 0.0;
    /// Largest thickness (mm): for residual, how far it stands off the design surface (a piece
    /// clear of the design, such as the last skin of a bulge's underside, counts with its own
    /// thickness along the beam); for over-ablation, its depth into the design.
    double max_mm = 0.0;
    Eigen::Vector3d where = Eigen::Vector3d::Zero();  ///< where the max is (mm, scan frame)
};

/// The result against the design over the design's floors: the columns whose first design
/// surface along the beam faces it within 30° (the occlusal surface, the shoulder) and lies
/// under material the design removes. Per column, the signed distance along the beam from the
/// design to the result's surface: residual above, over-ablation below. A max is one column;
/// these say how much of the floors misses the tolerance, which is what a clinician judges.
struct FloorDeviation {
    double area_mm2 = 0.0;               ///< the floors' area, projected across the beam
    double residual_tolerance_mm = 0.0;  ///< one layer step of the path
    double over_tolerance_mm = 0.0;      ///< one pass depth of the faster-cutting tissue
    double residual_beyond = 0.0;        ///< share of the area with residual > its tolerance
    double over_beyond = 0.0;            ///< share of the area cut deeper than its tolerance
    double residual_p99_mm = 0.0;        ///< 99th percentile over the area (0 where none)
    double over_p99_mm = 0.0;
};

/// The simulated result against the design (a prepared mesh).
struct AblationMetrics {
    /// Residual inside the tooth: its max is the thickness left on the design.
    Deviation residual;
    /// Residual in the columns on the original's outer surface (a neighbouring column has no
    /// original material at that height): such a column is partly air, its material known to
    /// half a pitch only, and the outermost columns, reached by the flank of lines that stop
    /// within half a spot of the tooth, fall behind by about a tenth of a layer per layer. Its
    /// volume is also in `residual`; its max is reported here and not in `residual.max_mm`.
    Deviation edge_residual;
    Deviation over_ablation;
    FloorDeviation floors;
    double design_removal_mm3 = 0.0;  ///< inside the original, outside the design
    double removed_mm3 = 0.0;
};

class AblationSimulator {
  public:
    /// \param tooth  closed mesh of the original tooth (mm, scan frame).
    /// \param path   the job (validate_path); its material model is used.
    /// \param enamel optional closed mesh whose inside is enamel (else the material model's
    ///               enamel thickness).
    /// Errors: InvalidInput (empty or non-finite tooth, invalid path, voxel out of range, a
    /// grid too large: try a coarser voxel), Unsupported (layers with different beam
    /// directions), Cancelled.
    [[nodiscard]] static Result<AblationSimulator> create(const TriMesh& tooth,
                                                          std::shared_ptr<const LaserPath> path,
                                                          const AblationOptions& options = {},
                                                          const TriMesh* enamel = nullptr,
                                                          Report* report = nullptr,
                                                          const Progress& progress = {});

    // ---- the job clock ----
    double job_time_s() const;  ///< the whole job (the path's time estimate)
    double time_s() const;      ///< how far the simulation has got
    bool finished() const { return time_s() >= job_time_s(); }
    /// Where the head is at the simulated time.
    PathSchedule::Position position() const;
    const PathSchedule& schedule() const;

    /// Removes what the path marks up to job time t_s (clamped; going back is InvalidInput).
    /// Errors: InvalidInput (t before the current time, not finite), Cancelled.
    [[nodiscard]] Result<void> advance_to(double t_s, const Progress& progress = {});
    /// Advances to the start of the pass `passes` passes on (layer boundaries included).
    [[nodiscard]] Result<void> advance_passes(int passes, const Progress& progress = {});
    /// Advances to the start of the layer `layers` layers on (or the end).
    [[nodiscard]] Result<void> advance_layers(int layers, const Progress& progress = {});
    /// Runs to the end of the job, reporting progress per layer.
    [[nodiscard]] Result<void> run(const Progress& progress = {});

    /// Material removed so far (mm³) and its share of the path's planned volume.
    double removed_mm3() const;
    double fraction_removed() const;

    // ---- the surface ----
    /// Bricks whose part of the surface changed since the last call (sorted, no duplicates);
    /// the first call after create lists every brick that holds surface.
    std::vector<BrickKey> take_dirty_bricks();
    /// That brick's part of the current surface (mm, scan frame; outward normals); empty when
    /// the brick holds none. Bricks tile the surface: their union is surface() up to welding
    /// (surface() merges the vertices bricks share and drops slivers that collapse on a lattice
    /// point; area within 0.1 %).
    MeshArrays brick_surface(const BrickKey& brick) const;
    /// The whole current surface as one closed, welded, manifold mesh: vertices where two sheets
    /// touch are split, and specks (components under kSpeckVolumeFraction of the largest one's
    /// volume: slivers cut loose from the tooth) are left out; `specks` says how many and how
    /// much.
    [[nodiscard]] Result<MeshArrays> surface(const Progress& progress = {},
                                             ComponentDrop* specks = nullptr) const;

    /// Where the beam line through `point` (its nearest column) meets the current surface: the
    /// first material seen from the source; nullopt when the column is empty or off the grid.
    std::optional<Eigen::Vector3d> surface_along_beam(const Eigen::Vector3d& point) const;

    /// Residual and over-ablation against `design` (closed).
    /// Errors: InvalidInput (empty or non-finite design).
    [[nodiscard]] Result<AblationMetrics> compare(const TriMesh& design) const;

    /// Goes on with a longer job: `longer` begins with this job's layers, unchanged, and adds
    /// layers after them (finishing jobs); what was simulated stays, and run() simulates the
    /// rest. Errors: InvalidInput (not this job with layers added: fewer layers, another beam,
    /// laser or material; or an invalid path).
    [[nodiscard]] Result<void> extend(std::shared_ptr<const LaserPath> longer);

    /// The current column model (the dexels with their tissues) and its frame: what a scan
    /// along the beam after this much of the job measures (LaserPlanner::create_finishing).
    const laser_detail::MaterialColumns& columns() const;
    const laser_detail::BeamFrame& frame() const;

    double voxel_mm() const;
    double mesh_voxel_mm() const;
    /// Bytes held by the column model and its working arrays.
    std::size_t memory_bytes() const;

    AblationSimulator(AblationSimulator&&) noexcept;
    AblationSimulator& operator=(AblationSimulator&&) noexcept;
    ~AblationSimulator();

  private:
    struct Impl;
    AblationSimulator();
    std::unique_ptr<Impl> impl_;
};

/// What the CLI's `ablate` writes.
struct AblationResult {
    MeshArrays surface;                      ///< closed result mesh
    MeshArrays initial_surface;              ///< with AblationOptions::initial_surface; else empty
    std::size_t specks_removed = 0;          ///< detached specks left out of `surface`
    double specks_mm3 = 0.0;                 ///< their volume together
    std::optional<AblationMetrics> metrics;  ///< with a design
    double removed_mm3 = 0.0;
    double time_s = 0.0;  ///< the job's time (s)
    std::uint64_t pulses = 0;
    double voxel_mm = 0.0;
    double mesh_voxel_mm = 0.0;  ///< pitch of `surface`'s lattice
    std::optional<RobotNoise> noise;
};

/// One-off: create, run, surface and (with a design) compare.
/// Errors: those of AblationSimulator.
[[nodiscard]] Result<AblationResult> simulate_ablation(const TriMesh& tooth, const LaserPath& path,
                                                       const AblationOptions& options = {},
                                                       const TriMesh* design = nullptr,
                                                       const TriMesh* enamel = nullptr,
                                                       Report* report = nullptr,
                                                       const Progress& progress = {});

/// REPORT.json: {"removed_mm3", "residual": {"volume_mm3", "max_mm", "where"}, "over_ablation":
/// {...}, "floors": {"area_mm2", "residual_tolerance_mm", "residual_beyond", "residual_p99_mm",
/// "over_tolerance_mm", "over_beyond", "over_p99_mm"}, "design_removal_mm3", "time_s",
/// "pulses", "voxel_mm", "noise": {...} or null}.
std::string ablation_report_to_json(const AblationResult& result);

}  // namespace crownprep::geo
