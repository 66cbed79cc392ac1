// Placeholder until the window lands.
#include "app/gui/gui_commands.h"

#include <cstdio>

namespace crownprep::gui {
int gui_command(const cli::Args&) { std::fprintf(stderr, "gui: not built yet\n"); return 3; }
int render_command(const cli::Args&) { std::fprintf(stderr, "render: not built yet\n"); return 3; }
}  // namespace crownprep::gui
