#pragma once
// Internal to geometry/volume: a walk over a DICOM file's element headers, before GDCM reads it.
// GDCM allocates every value at the length its header claims before it finds the file too short,
// so a 500-byte file claiming a 4 GiB element costs seconds and gigabytes. This walk refuses any
// element, item or pixel data longer than what is left in the file, so nothing GDCM then
// allocates is larger than the file itself.

#include <filesystem>

#include "geometry/core/result.h"

namespace crownprep::geo::detail {

/// Checks the lengths of the data elements of `file` (DICOM Part 10 with or without preamble and
/// file meta; explicit or implicit VR little endian, explicit VR big endian; sequences and items
/// are walked into, encapsulated fragments skipped). Stops at the pixel data unless
/// `through_pixel_data`, and at a deflated data set (GDCM inflates it).
/// Errors: InvalidInput ("element (0008,1090) at byte 192 claims 1325400064 bytes; 333 are left",
/// "the file ends N bytes before the end of its pixel data (truncated file?)", "no valid DICOM
/// element header at byte N": an explicit-VR header without a valid VR), Io (unreadable).
[[nodiscard]] Result<void> check_dicom_element_lengths(const std::filesystem::path& file,
                                                       bool through_pixel_data);

}  // namespace crownprep::geo::detail
