#include "app/gui/script.h"

#include <sstream>

namespace crownprep::gui {

namespace {

struct Arity {
    const char* verb;
    int min, max;  ///< max < 0: unbounded
    const char* args;
};

// The table in columns (one entry a line would triple its length).
// clang-format off
constexpr Arity kVerbs[] = {
    {"size", 2, 2, "W H"},          {"open", 1, -1, "PATH..."},      {"sample", 0, 0, ""},
    {"view", 1, 1, "NAME"},         {"fit", 0, 0, ""},               {"orbit", 2, 2, "YAW PITCH"},
    {"zoom", 1, 1, "F"},            {"pick", 2, 2, "X Y"},           {"focus", 2, 2, "X Y"},
    {"clip", 1, 3, "off|x|y|z [POS] [flip]"},                        {"visible", 2, 2, "NAME 0|1"},
    {"opacity", 2, 2, "NAME V"},    {"color", 4, 4, "NAME R G B"},   {"screenshot", 1, 1, "PATH"},
    {"screenshot-window", 1, 1, "PATH"},                             {"state", 1, 1, "PATH"},
    {"wait", 1, 1, "N"},            {"quit", 0, 0, ""},              {"tool", 1, 1, "KEY"},
    {"action", 1, -1, "NAME [ARGS]"},                                {"drag", 4, 4, "X0 Y0 X1 Y1"},
    {"right-click", 2, 2, "X Y"},   {"set", 2, 2, "KEY VALUE"},      {"save", 0, 1, "[PATH]"},
    {"undo", 0, 0, ""},             {"redo", 0, 0, ""},              {"run-all", 0, 0, ""},
};
// clang-format on

}  // namespace

geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text, std::string_view source,
                                                     const ActionLookup& actions) {
    std::vector<ScriptCommand> out;
    std::istringstream in{std::string(text)};
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
        std::istringstream words(line);
        ScriptCommand cmd;
        cmd.line = number;
        if (!(words >> cmd.verb)) continue;
        for (std::string w; words >> w;) cmd.args.push_back(w);
        const auto where = std::string(source) + ":" + std::to_string(number) + ": ";
        int min = 0, max = 0;
        bool known = false;
        for (const auto& a : kVerbs)
            if (cmd.verb == a.verb) {
                min = a.min;
                max = a.max;
                known = true;
            }
        // A tool action, as `NAME ARGS` or `action NAME ARGS`.
        const std::string action =
            cmd.verb == "action" && !cmd.args.empty() ? cmd.args[0] : cmd.verb;
        const int given = static_cast<int>(cmd.args.size()) - (cmd.verb == "action" ? 1 : 0);
        if (const auto arity = actions(action); arity && (!known || cmd.verb == "action")) {
            min = arity->min_args;
            max = arity->max_args;
            known = true;
            if (given < min || given > max)
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       where + "'" + action + "' takes " + std::to_string(min) +
                                           (max == min ? "" : "-" + std::to_string(max)) +
                                           " argument(s), got " + std::to_string(given));
            out.push_back(std::move(cmd));
            continue;
        }
        if (cmd.verb == "action")
            return geo::make_error(
                geo::ErrorCode::InvalidInput,
                where + "no tool has the action '" + action + "' (see 'crownprep gui --help')");
        if (!known)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   where + "unknown command '" + cmd.verb +
                                       "' (see 'crownprep gui --help' for the script commands)");
        const int n = static_cast<int>(cmd.args.size());
        if (n < min || (max >= 0 && n > max))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   where + "'" + cmd.verb + "' takes " + std::to_string(min) +
                                       (max == min ? ""
                                        : max < 0  ? "+"
                                                   : "-" + std::to_string(max)) +
                                       " argument(s), got " + std::to_string(n));
        out.push_back(std::move(cmd));
    }
    return out;
}

std::string script_commands_help() {
    std::string s = " ";
    int col = 1;
    for (const auto& a : kVerbs) {
        std::string item =
            std::string(" ") + a.verb + (*a.args ? std::string(" ") + a.args : "") + " |";
        if (col + item.size() > 96) {
            s += "\n ";
            col = 1;
        }
        s += item;
        col += static_cast<int>(item.size());
    }
    return s;
}

}  // namespace crownprep::gui
