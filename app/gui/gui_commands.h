#pragma once
// The subcommands that need OpenGL: the window, and offscreen rendering to PNG.

#include "app/cli/commands.h"

namespace crownprep::gui {

/// crownprep gui [CASE.json|MESH...]: opens the window (no args: the built-in sample case).
int gui_command(const cli::Args& args);
/// crownprep render CASE.json|MESH --out PNG [--size WxH] [--view NAME]
int render_command(const cli::Args& args);

}  // namespace crownprep::gui
