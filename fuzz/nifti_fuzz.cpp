// Fuzz harness: NIfTI-1, as .nii.gz when the input starts with the gzip magic, else as .nii.
#include "fuzz/fuzz_common.h"
#include "geometry/volume/volume_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    const auto path = crownprep::fuzz::write_input(gz ? "input.nii.gz" : "input.nii", data, size);
    Report report;
    (void)read_volume_file(path, &report);
    return 0;
}
