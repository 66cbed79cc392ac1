// Fuzz harness: one DICOM file (a slice or a multi-frame image) through GDCM and our parsing: the
// content sniffing, the header scan and the full read into a Volume, on the calling thread.
#include "fuzz/fuzz_common.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const auto path = crownprep::fuzz::write_input("input.dcm", data, size);
    DicomReadOptions options;
    options.threads = 1;
    (void)looks_like_dicom(path);
    (void)scan_dicom_folder(path, options);
    Report report;
    (void)read_dicom_series(path, &report, options);
    return 0;
}
