#pragma once
// The frames of the built-in sample case: where `crownprep sample --seed N` puts its CBCT relative
// to its scan. Shared by the app (which writes the case) and the geometry tests (which check the
// registration against it).

#include <Eigen/Geometry>

#include <cstdint>

namespace crownprep::geo {

/// The rigid CT→scan transform of the sample case for `seed` (deterministic): the CBCT frame is the
/// scan frame rotated by 10-30° about a tilted axis (sign varying) and moved to where a lower left
/// first molar sits in DICOM patient coordinates (LPS, mm). Maps CT-frame points into the scan
/// frame: p_scan = sample_ct_to_scan(seed) · p_ct.
Eigen::Isometry3d sample_ct_to_scan(std::uint64_t seed);

}  // namespace crownprep::geo
