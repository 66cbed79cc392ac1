// crownprep case: check a case file; list the parameter table and the design presets.

#include <cstdio>
#include <string>

#include "app/case/case_file.h"
#include "app/case/stage_id.h"
#include "app/cli/args.h"
#include "app/cli/commands.h"

namespace crownprep::cli {

namespace {

void print_parameters() {
    std::printf("%-24s %-8s %-22s %-10s %-18s %s\n", "key", "unit", "range", "default", "flag",
                "stage");
    for (const app::ParameterSpec& s : app::parameter_table()) {
        char range[64], def[32];
        if (s.kind == app::ParamKind::Choice) {
            std::string names;
            for (const char* c : s.choices) names += std::string(names.empty() ? "" : "|") + c;
            std::snprintf(range, sizeof range, "%s", names.c_str());
            std::snprintf(def, sizeof def, "%s", s.choices[static_cast<std::size_t>(s.default_value)]);
        } else {
            std::snprintf(range, sizeof range, "[%g, %g]", s.min, s.max);
            std::snprintf(def, sizeof def, "%g", s.default_value);
        }
        std::printf("%-24s %-8s %-22s %-10s %-18s %s\n      %s\n", s.key, s.unit, range, def,
                    s.cli_flag ? s.cli_flag : "", app::stage_key(s.stage), s.help);
    }
    for (auto [kind, title] : {std::pair{app::PresetKind::Design, "design presets (design --preset NAME)"},
                               std::pair{app::PresetKind::Laser, "laser presets (laser --preset NAME)"}}) {
        std::printf("\n%s:\n", title);
        for (const app::ParameterPreset& p : app::presets(kind)) {
            std::string values;
            for (const auto& [id, v] : p.values) {
                app::ParameterValues pv;
                (void)pv.set(id, v);
                values += std::string(values.empty() ? "" : ", ") + app::spec(id).key + "=" + pv.text(id);
            }
            std::printf("  %-20s %s\n      %s\n      %s\n", p.key.c_str(), p.label.c_str(), values.c_str(),
                        p.source.c_str());
        }
    }
}

}  // namespace

int case_command(const Args& args) {
    const char* usage =
        "usage: crownprep case check CASE.json | crownprep case params\n"
        "  check   validates a case file: version, field types, parameters against the table,\n"
        "          that every input exists; prints the normalised case as JSON on success\n"
        "  params  lists every parameter (key, unit, range, default, CLI flag, stage, help) and\n"
        "          the design presets";
    auto parsed = parse_args(args, {}, {"--help"});
    if (!parsed) return fail("case", parsed.error().message, kExitUsage);
    if (parsed->has("--help")) {
        std::puts(usage);
        return kExitOk;
    }
    if (parsed->positional.size() == 1 && parsed->positional[0] == "params") {
        print_parameters();
        return kExitOk;
    }
    if (parsed->positional.size() != 2 || parsed->positional[0] != "check") {
        std::fprintf(stderr, "%s\n", usage);
        return kExitUsage;
    }
    auto c = app::load_case(parsed->positional[1]);
    if (!c) return fail("case", c.error());
    std::fputs(app::case_to_json(*c, c->file.parent_path()).c_str(), stdout);
    return kExitOk;
}

}  // namespace crownprep::cli
