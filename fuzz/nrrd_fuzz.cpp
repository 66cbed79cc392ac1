// Fuzz harness: NRRD with an attached header (raw, gzip or ASCII data; a "data file" field points
// the reader at another file of the scratch folder or nowhere).
#include "fuzz/fuzz_common.h"
#include "geometry/volume/volume_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const auto path = crownprep::fuzz::write_input("input.nrrd", data, size);
    Report report;
    (void)read_volume_file(path, &report);
    return 0;
}
