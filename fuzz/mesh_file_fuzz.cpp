// Fuzz harness: read_scene on a file without an extension, the way `crownprep info FILE` meets an
// unnamed download: the format is sniffed from the first bytes, then the whole reader runs.
#include "fuzz/fuzz_common.h"
#include "geometry/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const auto path = crownprep::fuzz::write_input("mesh_without_extension", data, size);
    Report report;
    (void)read_scene(path, &report);
    return 0;
}
