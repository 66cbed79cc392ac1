#include "app/cli/stage_flags.h"

#include <cstdio>

namespace crownprep::cli {

std::set<std::string> parameter_flags(app::StageId stage) {
    std::set<std::string> out;
    for (const auto& s : app::parameter_table())
        if (s.stage == stage && s.cli_flag) out.insert(s.cli_flag);
    return out;
}

std::string parameter_flags_help(app::StageId stage) {
    std::string out;
    for (const auto& s : app::parameter_table()) {
        if (s.stage != stage || !s.cli_flag) continue;
        char line[512];
        if (s.kind == app::ParamKind::Choice) {
            std::string names;
            for (const char* c : s.choices) names += std::string(names.empty() ? "" : "|") + c;
            std::snprintf(line, sizeof line, "  %s %s\n      %s (default %s)\n", s.cli_flag,
                          names.c_str(), s.help, s.choices[static_cast<std::size_t>(s.default_value)]);
        } else {
            std::snprintf(line, sizeof line, "  %s %s\n      %s (%g..%g, default %g)\n", s.cli_flag,
                          *s.unit ? s.unit : "N", s.help, s.min, s.max, s.default_value);
        }
        out += line;
    }
    return out;
}

geo::Result<void> read_parameter_flags(const ParsedArgs& args, app::StageId stage,
                                       app::ParameterValues& values) {
    for (const auto& s : app::parameter_table()) {
        if (s.stage != stage || !s.cli_flag) continue;
        auto v = args.get(s.cli_flag);
        if (!v) continue;
        if (auto ok = values.set(s.id, *v); !ok)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   std::string(s.cli_flag) + ": " + ok.error().message);
    }
    return {};
}

std::string preset_names(app::PresetKind kind) {
    std::string s;
    for (const auto& p : app::presets(kind)) s += (s.empty() ? "" : ", ") + p.key;
    return s;
}

geo::Result<void> apply_preset_flag(const ParsedArgs& args, app::PresetKind kind, app::ParameterValues& values) {
    auto name = args.get("--preset");
    if (!name) return {};
    const app::ParameterPreset* preset = app::find_preset(kind, *name);
    if (!preset)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "--preset: unknown preset '" + *name + "' (one of " + preset_names(kind) + ")");
    return app::apply_preset(*preset, values);
}

}  // namespace crownprep::cli
