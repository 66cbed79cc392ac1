#pragma once
// Reading and writing CT volumes as DICOM series (GDCM). One file per slice on write (CT Image
// Storage, Explicit VR Little Endian); on read, any image series GDCM can decode, one file per
// slice or one multi-frame file.
//
// Storage choice on write: signed 16-bit pixels (PixelRepresentation 1, BitsStored 16) holding HU
// directly, RescaleSlope 1, RescaleIntercept 0, RescaleType HU. So write → read is bit-exact.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

struct DicomWriteOptions {
    std::string patient_name = "CROWNPREP^SAMPLE";
    std::string patient_id = "CROWNPREP-SAMPLE";
    std::string study_description = "crownprep sample";
    std::string series_description = "crownprep synthetic CBCT";
    std::string study_date = "20240101";  ///< YYYYMMDD; fixed so the files are reproducible
    /// 0: fresh UIDs from gdcm::UIDGenerator (unique per call). Otherwise every UID is derived from
    /// this seed ("2.25." + a 128-bit hash), so the same seed and volume give byte-identical files.
    std::uint64_t uid_seed = 0;
    /// Allow replacing a non-empty `dir`: the old folder is moved aside, the new one renamed in,
    /// then the old one removed.
    bool overwrite = false;
};

/// Writes `volume` as slice_0001.dcm … slice_NNNN.dcm (one per k) into the folder `dir`,
/// atomically: everything goes to a temporary sibling folder first, which is then renamed onto
/// `dir`. On any failure (or cancel) neither the temporary folder nor a partial `dir` is left, and
/// an existing `dir` is untouched. ImagePositionPatient of slice k = voxel_to_patient(0, 0, k);
/// ImageOrientationPatient = direction columns 0 (row) and 1 (column); PixelSpacing = spacing
/// (j \ i, DICOM's row-spacing-first order); SliceThickness = spacing k.
/// \pre direction columns 0 and 1 orthonormal (DICOM IOP); column 2 a unit vector (normally their
/// cross product; a left-handed volume reads back with k reversed, same patient geometry).
/// Errors: InvalidInput (bad volume, non-orthonormal direction, `dir` exists and is not empty while
/// !overwrite, `dir` is a file), Io (parent folder missing, write or rename failed), Cancelled.
[[nodiscard]] Result<void> write_dicom_series(const std::filesystem::path& dir,
                                              const Volume& volume,
                                              const DicomWriteOptions& options = {},
                                              const Progress& progress = {});

struct DicomReadOptions {
    std::string series_uid;  ///< SeriesInstanceUID to load; empty: the series with most slices
    bool recursive = false;  ///< also scan sub-folders
    std::size_t max_voxels = std::size_t{1} << 30;  ///< refuse larger volumes (2 GiB of int16)
    /// Largest allowed deviation of one slice step from the mean step, relative to the mean. A
    /// missing slice (a step twice the others) or uneven steps exceed it: InvalidInput.
    double max_spacing_deviation = 0.01;
    /// Threads that read headers and decode slices (0: all hardware threads, 1: the calling
    /// thread only). The result does not depend on it.
    int threads = 0;
};

/// One series found in a folder.
struct DicomSeriesSummary {
    std::string series_uid;
    std::string modality;
    std::string description;
    std::size_t num_files = 0;
    std::size_t num_frames = 0;  ///< slices: files × NumberOfFrames
    int rows = 0, columns = 0;   ///< of the first file
};

/// What a folder holds, before any pixel is decoded.
struct DicomFolderScan {
    std::vector<DicomSeriesSummary> series;        ///< most frames first
    std::vector<std::filesystem::path> not_dicom;  ///< files GDCM could not parse
    std::vector<std::filesystem::path>
        not_image;  ///< DICOM files without pixel data (RT plan, SR, …)
};

/// Whether `file` is a DICOM Part 10 file by its content ("DICM" after the 128-byte preamble),
/// whatever its name or extension.
bool looks_like_dicom(const std::filesystem::path& file);

/// Lists the image series in `dir` (headers only; fast); `dir` may also be one DICOM file.
/// Errors: Io (neither a file nor a folder, unreadable).
[[nodiscard]] Result<DicomFolderScan> scan_dicom_folder(const std::filesystem::path& dir,
                                                        const DicomReadOptions& options = {});

/// Loads one series of `dir` (a folder, or one DICOM file: a multi-frame Enhanced CT or a single
/// slice) into a Volume of HU (stored value × RescaleSlope + RescaleIntercept,
/// rounded and clamped to int16). Slices are ordered by the projection of ImagePositionPatient on
/// the slice normal (row × column of ImageOrientationPatient), never by file name or
/// InstanceNumber; direction = (row, column, normal), spacing k = the (uniform) step between
/// positions. A single slice gets spacing k from SpacingBetweenSlices or SliceThickness. A
/// multi-frame file uses its per-frame positions (Enhanced CT functional groups) when present, else
/// its first position and SpacingBetweenSlices/SliceThickness. Non-DICOM files and DICOM files
/// without pixels are skipped and counted in `report`; so are other series in the folder. Errors:
/// Io (folder unreadable), NotFound (no image series, `series_uid` absent), InvalidInput
/// (duplicated positions, non-uniform or missing slices, mixed sizes/orientations/pixel spacing,
/// missing positions, truncated or undecodable pixel data — naming the file —, more than
/// max_voxels), Unsupported (colour images, gantry tilt / sheared stacks, float pixels, mixed
/// multi-frame and single-frame files), Cancelled.
[[nodiscard]] Result<Volume> read_dicom_series(const std::filesystem::path& dir,
                                               Report* report = nullptr,
                                               const DicomReadOptions& options = {},
                                               const Progress& progress = {});

}  // namespace crownprep::geo
