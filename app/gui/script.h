#pragma once
// The GUI script: a small line-based language that drives the real window for tests and docs.
//
//   # comment                   blank lines and comments are ignored
//   size W H                    resize the window (pixels)
//   open PATH [PATH...]         open a case.json or meshes (waits until loaded)
//   sample                      open the built-in sample case
//   view iso|occlusal|buccal|lingual|mesial|distal
//   fit | orbit YAW PITCH | zoom FACTOR
//   pick X Y | focus X Y        a left click / double click at window pixel (X, Y), top-left origin
//   drag X0 Y0 X1 Y1 | right-click X Y
//   clip off | clip x|y|z POS [flip]
//   visible NAME 0|1 | opacity NAME VALUE | color NAME R G B
//   screenshot PATH | screenshot-window PATH | state PATH
//   wait N | quit
//   tool KEY                    make a tool active (the PLAN panel's buttons)
//   action NAME [ARGS]          a tool's action (also callable as NAME [ARGS])
//   set KEY VALUE               any parameter of the table (one undo step)
//   save [PATH] | undo | redo
//   run-all                     bring every stale stage up to date (the PLAN panel's button)
//
// Every command waits until no load or stage job runs and no animation plays. A failing command
// is logged and the script goes on; `quit` then returns exit code 3.

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::gui {

class ToolSet;

struct ScriptCommand {
    std::string verb;
    std::vector<std::string> args;
    int line = 0;  ///< 1-based line in the script; 0 for commands from flags
};

/// How many arguments a tool's action takes.
struct ActionArity {
    int min_args = 0, max_args = 0;
};
/// The arity of the action called `name`, or nothing when no tool offers it.
using ActionLookup = std::function<std::optional<ActionArity>(std::string_view name)>;

/// Parses and checks verbs and argument counts against the script commands and the actions
/// `actions` knows. Needs nothing of the window (the fuzz harness links it alone).
/// Errors: InvalidInput naming `source` and the line.
[[nodiscard]] geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text,
                                                                   std::string_view source,
                                                                   const ActionLookup& actions);
/// The same with the real tools' actions (script_tools.cpp).
[[nodiscard]] geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text,
                                                                   std::string_view source,
                                                                   const ToolSet& tools);

/// The script commands with their arguments, for the help text.
std::string script_commands_help();
/// The script commands and every tool's actions, for `crownprep gui --help` (script_tools.cpp).
std::string script_help(const ToolSet& tools);

}  // namespace crownprep::gui
