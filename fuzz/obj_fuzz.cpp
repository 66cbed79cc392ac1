// Fuzz harness: Wavefront OBJ, from the bytes of the file to the
// repaired TriMesh (the in-memory parser read_mesh calls, then its repairs).
#include "fuzz/fuzz_common.h"
#include "geometry/io/mesh_io_detail.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const std::string_view bytes = crownprep::fuzz::as_text(data, size);
    Report report;
    MeshReadOptions options;
    auto soup = io_detail::parse_obj(bytes, report);
    if (soup) (void)io_detail::finish_mesh(*soup, report, options);
    return 0;
}
