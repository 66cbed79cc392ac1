// Fuzz harness: the JSON files the CLI reads, all from the same input: --transform (fuse),
// --margin and --axis (design, evaluate), --design (evaluate) and --path (ablate), through the
// same functions the commands call.
#include "app/case/stages/stage_common.h"
#include "fuzz/fuzz_common.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/laser/path_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep;
    const auto path = fuzz::write_input("input.json", data, size);
    (void)app::stages::read_transform_file(path);
    (void)app::stages::read_margin_file(path);
    (void)app::stages::read_axis_file(path);
    geo::Report report;
    (void)geo::read_design_json(path, &report);
    // `ablate --path` and a saved case's laser_path.json: the pull reader on the raw bytes, and on
    // the same document as nlohmann writes it back (other spacing and escapes).
    (void)geo::read_path_file(path);
    if (auto j = app::stages::read_json_file(path)) (void)geo::path_from_json(j->dump());
    return 0;
}
