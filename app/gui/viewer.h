#pragma once
// The interactive window: GLFW + ImGui 1.86 + the renderer, driven by the user or by a script.

#include <filesystem>
#include <vector>

#include "app/gui/script.h"

namespace crownprep::gui {

struct ViewerOptions {
    std::vector<std::filesystem::path> open;  ///< a case.json or meshes to open at start
    bool open_sample = false;                 ///< open the built-in sample case at start
    std::vector<ScriptCommand> script;        ///< run one command per frame once loads finish
    int width = 1600, height = 1000;          ///< initial window size, pixels
};

/// Opens the window and runs until it is closed or the script quits. Returns the exit code:
/// 0, or 3 when the window cannot be created or a script command failed.
int run_viewer(const ViewerOptions& options);

}  // namespace crownprep::gui
