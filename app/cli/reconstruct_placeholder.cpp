// Temporary until the reconstruction lands.
#include <cstdio>
#include "app/cli/commands.h"
namespace crownprep::cli {
int reconstruct_command(const Args&) { std::fprintf(stderr, "crownprep reconstruct: not built yet\n"); return kExitFailure; }
}  // namespace crownprep::cli
