#pragma once
// The built-in sample case on disk: tooth_truth.stl, scan.stl, cbct/ (DICOM), truth.json, case.json.

#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>

#include "geometry/core/progress.h"
#include "geometry/core/result.h"

namespace crownprep::app {

/// Bumped whenever the generator's output changes, so a cached sample from an older build is
/// regenerated instead of silently reused (written to truth.json as "generator").
inline constexpr int kSampleGeneratorVersion = 3;

/// Whether `dir` holds a complete sample case written by this generator version.
bool is_current_sample(const std::filesystem::path& dir);

struct SampleCaseSummary {
    std::filesystem::path case_file;
    std::size_t tooth_triangles = 0;
    std::size_t scan_triangles = 0;
    std::array<int, 3> cbct_dims{};
    double voxel_mm = 0;
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();
};

/// The rigid CT→scan transform used for `seed`: forwards to geo::sample_ct_to_scan
/// (geometry/sample/sample_frames.h), where the geometry tests can reach it too.
Eigen::Isometry3d sample_ct_to_scan(std::uint64_t seed);

/// Generates the whole sample case for `seed` into `dir`, atomically: everything is written into
/// a temporary sibling folder which is renamed onto `dir` at the end. `dir` must not exist or be
/// empty unless `overwrite`. Errors: Io, InvalidInput, Cancelled.
[[nodiscard]] geo::Result<SampleCaseSummary> generate_sample_case(const std::filesystem::path& dir,
                                                                  std::uint64_t seed, bool overwrite,
                                                                  const geo::Progress& progress = {});

}  // namespace crownprep::app
