#pragma once
// The GUI script: a small line-based language that drives the real window for tests and docs.
//
//   # comment                   blank lines and comments are ignored
//   size W H                    resize the window (pixels)
//   open PATH [PATH...]         open a case.json or meshes (waits until loaded)
//   sample                      open the built-in sample case
//   view iso|occlusal|buccal|lingual|mesial|distal
//   fit                         fit the visible objects to the view
//   orbit YAW_DEG PITCH_DEG     rotate the camera about the target
//   zoom FACTOR                 < 1 zooms in
//   pick X Y                    a left click at window pixel (X, Y), top-left origin: BVH pick
//   focus X Y                   a double click at (X, Y): pick and centre the view on the point
//   clip off | clip x|y|z POS [flip]   section plane at POS in [0, 1] across the scene bounds
//   visible NAME 0|1            show or hide an object
//   opacity NAME VALUE          0..1
//   color NAME R G B            sRGB 0..1
//   screenshot PATH             the 3D view, offscreen at the window's size (PNG, atomic)
//   screenshot-window PATH      the whole window with its panels
//   state PATH                  write the reached state as JSON (objects, picks, camera, log)
//   wait N                      let N frames pass
//   quit                        close the window (exit code 0, or 3 if a command failed)
//
// Every command waits until no load is running. A failing command is logged and the script goes
// on; `quit` then returns exit code 3.

#include <string>
#include <string_view>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::gui {

struct ScriptCommand {
    std::string verb;
    std::vector<std::string> args;
    int line = 0;  ///< 1-based line in the script; 0 for commands from flags
};

/// Parses and checks verbs and argument counts. Errors: InvalidInput naming `source` and the line.
[[nodiscard]] geo::Result<std::vector<ScriptCommand>> parse_script(std::string_view text,
                                                                   std::string_view source);

}  // namespace crownprep::gui
