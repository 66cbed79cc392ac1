#include "app/gui/script.h"

#include <sstream>

namespace crownprep::gui {

namespace {

struct Arity {
    const char* verb;
    int min, max;  ///< max < 0: unbounded
};

constexpr Arity kVerbs[] = {
    {"size", 2, 2},    {"open", 1, -1},     {"sample", 0, 0},     {"view", 1, 1},
    {"fit", 0, 0},     {"orbit", 2, 2},     {"zoom", 1, 1},       {"pick", 2, 2},
    {"focus", 2, 2},   {"clip", 1, 3},      {"visible", 2, 2},    {"opacity", 2, 2},
    {"color", 4, 4},   {"screenshot", 1, 1}, {"screenshot-window", 1, 1}, {"state", 1, 1},
    {"wait", 1, 1},    {"quit", 0, 0},
    // Workflow: tool NAME; action NAME; slice AXIS INDEX; slice-click AXIS U V; window W L;
    // drag X0 Y0 X1 Y1 (left-drag in the 3-D view, e.g. a margin point); right-click X Y.
    {"tool", 1, 1},    {"action", 1, 1},    {"slice", 2, 2},      {"slice-click", 3, 3},
    {"window", 2, 2},  {"drag", 4, 4},      {"right-click", 2, 2}, {"volume", 1, 2},
};

}  // namespace

geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text, std::string_view source) {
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
        const Arity* arity = nullptr;
        for (const auto& a : kVerbs)
            if (cmd.verb == a.verb) arity = &a;
        auto where = std::string(source) + ":" + std::to_string(number) + ": ";
        if (!arity)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   where + "unknown command '" + cmd.verb +
                                       "' (see 'crownprep gui --help' for the script commands)");
        const int n = static_cast<int>(cmd.args.size());
        if (n < arity->min || (arity->max >= 0 && n > arity->max))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   where + "'" + cmd.verb + "' takes " + std::to_string(arity->min) +
                                       (arity->max == arity->min ? "" : arity->max < 0 ? "+" : "-" + std::to_string(arity->max)) +
                                       " argument(s), got " + std::to_string(n));
        out.push_back(std::move(cmd));
    }
    return out;
}

}  // namespace crownprep::gui
