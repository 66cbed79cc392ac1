#pragma once
// CT volumes from single files: NRRD (attached or detached header; raw, gzip or ASCII data) and
// NIfTI-1 (.nii, .nii.gz). Research CBCT and micro-CT often come this way instead of as DICOM.
// Both place the grid in patient space; NIfTI's RAS world is converted to DICOM's LPS, so every
// Volume in crownprep shares one convention whatever file it came from.

#include <filesystem>

#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

/// Whether `path` names a volume file this reader understands (by extension: .nrrd, .nhdr,
/// .nii, .nii.gz).
bool is_volume_file(const std::filesystem::path& path);

/// Reads a NRRD or NIfTI-1 volume into HU (int16).
/// - NRRD: types int8..uint32, float, double; encodings raw, gzip, ascii; endian little/big;
///   `space directions` + `space origin` (or `spacings`), `space` LPS or RAS; `byte skip`.
/// - NIfTI-1 single file ("n+1"): datatypes uint8, int8, int16, uint16, int32, uint32, float32,
///   float64; scl_slope/scl_inter; sform (preferred) or qform; either byte order; 3-D (or 4-D
///   with one volume).
/// Values are clamped to int16 with a warning; floating-point data whose range is far below
/// HU (micro-CT attenuation, 0..0.02) is scaled so its 99.9th percentile maps to 3000, with a
/// warning naming the factor (a documented repair: the tooth thresholds then apply roughly).
/// Errors: Io (missing, unreadable, truncated data), Unsupported (a feature named in the
/// message), InvalidInput (malformed header field, named; absurd sizes).
[[nodiscard]] Result<Volume> read_volume_file(const std::filesystem::path& path,
                                              Report* report = nullptr);

/// A DICOM series folder (read_dicom_series) or a volume file (read_volume_file).
[[nodiscard]] Result<Volume> read_volume(const std::filesystem::path& path,
                                         Report* report = nullptr);

}  // namespace crownprep::geo
