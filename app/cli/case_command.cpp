#include <cstdio>

#include "app/case/case_file.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"

namespace crownprep::cli {

int case_command(const Args& args) {
    const char* usage =
        "usage: crownprep case check CASE.json\n"
        "  Validates a case file: version, field types and ranges, that every input exists.\n"
        "  Prints the normalised case as JSON on success.";
    auto parsed = parse_args(args, {}, {"--help"});
    if (!parsed) return fail("case", parsed.error().message, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    if (parsed->positional.size() != 2 || parsed->positional[0] != "check") {
        std::fprintf(stderr, "%s\n", usage);
        return kExitUsage;
    }
    auto c = app::load_case(parsed->positional[1]);
    if (!c) return fail("case", c.error().message, kExitBadInput);
    std::fputs(app::case_to_json(*c, c->file.parent_path()).c_str(), stdout);
    return kExitOk;
}

}  // namespace crownprep::cli
