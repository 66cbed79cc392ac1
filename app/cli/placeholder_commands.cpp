#include "app/cli/commands.h"
#include <cstdio>
namespace crownprep::cli {
int info_command(const Args&) { std::fprintf(stderr, "info: not built yet\n"); return 3; }
}  // namespace crownprep::cli
