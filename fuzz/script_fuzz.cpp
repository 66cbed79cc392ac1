// Fuzz harness: the window's script (`crownprep gui --script FILE`): parse_script checks verbs and
// argument counts against the tools' actions. Pure parsing: no window is opened.
//
// In the normal (replay) build the actions are the real tools'. The libFuzzer build has no GUI
// (CROWNPREP_FUZZ_SCRIPT_STANDALONE): there the parser is linked alone with a table of actions of
// every arity the real tools use (0, 0-1, 1, 1-2, 2, 0-3); the parser's paths do not depend on the
// names, only on whether an action is known and how many arguments it takes.
#include "app/gui/script.h"
#include "fuzz/fuzz_common.h"

#ifdef CROWNPREP_FUZZ_SCRIPT_STANDALONE
#include <array>
#include <utility>
#else
#include "app/gui/tools/tool.h"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#ifdef CROWNPREP_FUZZ_SCRIPT_STANDALONE
    static const std::array<std::pair<const char*, crownprep::gui::ActionArity>, 8> kActions{{
        {"segment", {0, 0}},
        {"cut", {0, 0}},
        {"animate", {0, 1}},
        {"animate-to", {1, 1}},
        {"slice", {1, 2}},
        {"seed", {2, 2}},
        {"laser", {0, 0}},
        {"margin-pick", {0, 3}},
    }};
    static const crownprep::gui::ActionLookup actions =
        [](std::string_view name) -> std::optional<crownprep::gui::ActionArity> {
        for (const auto& [n, a] : kActions)
            if (name == n) return a;
        return std::nullopt;
    };
#else
    static const crownprep::gui::ToolSet actions;
#endif
    (void)crownprep::gui::parse_script(crownprep::fuzz::as_text(data, size), "fuzz.script",
                                       actions);
    return 0;
}
