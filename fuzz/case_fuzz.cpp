// Fuzz harness: the case file (case.json), parsed and validated; a case that parses is written
// back and parsed again (it must: the writer's output is a valid case).
#include <cstdlib>

#include "app/case/case_file.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace crownprep;
    const std::string text(fuzz::as_text(data, size));
    const auto base = fuzz::scratch_dir();
    auto c = app::parse_case(text, base);
    if (!c) return 0;
    auto again = app::parse_case(app::case_to_json(*c, base), base);
    if (!again) std::abort();  // the writer made a file its own reader refuses
    return 0;
}
