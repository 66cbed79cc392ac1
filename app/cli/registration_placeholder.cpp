// Temporary until registration and fusion land.
#include <cstdio>
#include "app/cli/commands.h"
namespace crownprep::cli {
int register_command(const Args&) { std::fprintf(stderr, "crownprep register: not built yet\n"); return kExitFailure; }
int fuse_command(const Args&) { std::fprintf(stderr, "crownprep fuse: not built yet\n"); return kExitFailure; }
}  // namespace crownprep::cli
