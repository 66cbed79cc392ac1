#pragma once
// Internal to geometry/volume: a walk over a DICOM file's element headers, before GDCM reads it.
// GDCM allocates every value at the length its header claims before it finds the file too short,
// so a 500-byte file claiming a 4 GiB element costs seconds and gigabytes. This walk refuses any
// element, item or pixel data longer than what is left in the file, so nothing GDCM then
// allocates is larger than the file itself.

#include <filesystem>

#include "geometry/core/result.h"

namespace crownprep::geo::detail {

/// Checks the element structure of `file` before GDCM reads it (DICOM Part 10 with or without
/// preamble and file meta; explicit or implicit VR little endian, explicit VR big endian, deflated
/// data sets inflated here up to 256 MiB): every element, item and fragment fits in what is left of
/// the file (and of its sequence or item), delimiters have no length, items stand only in
/// sequences, the file meta group length matches, the file does not end inside the meta, a
/// sequence or a header. And, for the attributes GDCM asserts on: image pixel counts (0028,0002 /
/// 0010 / 0011 / 0100-0103) are one US value with 1-4 samples per pixel, groups 0018/0020/0028
/// carry a VR compatible with the standard's, a Recognition Code (0008,0010) names ACR-NEMA.
/// Stops at the top-level pixel data unless `through_pixel_data`.
/// Errors: InvalidInput naming the element and byte ("element (0008,1090) at byte 192 claims
/// 1325400064 bytes; 333 are left", "the file ends N bytes before the end of its pixel data
/// (truncated file?)", "no valid DICOM element header at byte N (corrupt file)"), Io (unreadable).
[[nodiscard]] Result<void> check_dicom_element_lengths(const std::filesystem::path& file,
                                                       bool through_pixel_data);

}  // namespace crownprep::geo::detail
