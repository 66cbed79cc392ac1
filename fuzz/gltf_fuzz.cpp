// Fuzz harness: glTF 2.0, JSON (.gltf) when the input starts with '{', else binary (.glb), through
// tinygltf and our accessor checks, to the repaired objects. External buffer URIs resolve against
// the scratch folder, which holds nothing but the input.
#include "fuzz/fuzz_common.h"
#include "geometry/io/mesh_io_detail.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep::geo;
    const std::string_view bytes = crownprep::fuzz::as_text(data, size);
    std::size_t i = 0;
    while (i < bytes.size() && io_detail::is_space(bytes[i])) ++i;
    const bool binary = !(i < bytes.size() && bytes[i] == '{');
    const auto path = crownprep::fuzz::scratch_dir() / (binary ? "input.glb" : "input.gltf");
    Report report;
    MeshReadOptions options;
    auto objects = io_detail::parse_gltf(path, bytes, binary, report, options);
    if (objects)
        for (const auto& o : *objects) (void)io_detail::finish_mesh(o.soup, report, options);
    return 0;
}
