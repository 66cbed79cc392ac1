// The window's script against the real tools: their actions' argument counts, and the help text
// that lists them (script.cpp holds the parser itself, which needs nothing of the window).

#include "app/gui/script.h"
#include "app/gui/tools/tool.h"

namespace crownprep::gui {

geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text, std::string_view source,
                                                     const ToolSet& tools) {
    return parse_script(text, source,
                        [&tools](std::string_view name) -> std::optional<ActionArity> {
                            if (Tool* t = tools.owner_of_action(name))
                                for (const auto& a : t->actions())
                                    if (name == a.name) return ActionArity{a.min_args, a.max_args};
                            return std::nullopt;
                        });
}

std::string script_help(const ToolSet& tools) {
    std::string s = "script commands ('#' starts a comment):\n" + script_commands_help();
    s += "\n\ntools (PLAN panel; `tool KEY`) and their actions (`action NAME ARGS` or `NAME "
         "ARGS`):\n";
    for (const auto& t : tools.tools()) {
        s += "  " + std::string(t->key()) + ": " + t->help() + "\n";
        for (const auto& a : t->actions())
            s += "      " + std::string(a.name) + (*a.args ? std::string(" ") + a.args : "") +
                 "  " + a.help + "\n";
    }
    return s;
}

}  // namespace crownprep::gui
