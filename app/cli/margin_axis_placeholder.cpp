// Temporary until the margin and axis stages land.
#include <cstdio>
#include "app/cli/commands.h"
namespace crownprep::cli {
int margin_command(const Args&) { std::fprintf(stderr, "crownprep margin: not built yet\n"); return kExitFailure; }
int axis_command(const Args&) { std::fprintf(stderr, "crownprep axis: not built yet\n"); return kExitFailure; }
}  // namespace crownprep::cli
