// Fuzz harness: the window's script (`crownprep gui --script FILE`): parse_script checks verbs and
// argument counts against the real tools' actions. Pure parsing: no window is opened.
#include "app/gui/script.h"
#include "app/gui/tools/tool.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const crownprep::gui::ToolSet tools;
    (void)crownprep::gui::parse_script(crownprep::fuzz::as_text(data, size), "fuzz.script", tools);
    return 0;
}
