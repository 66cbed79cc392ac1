#include "app/cli/commands.h"
#include <cstdio>
namespace crownprep::cli {
int info_command(const Args&) { std::fprintf(stderr, "info: not built yet\n"); return 3; }
int sample_command(const Args&) { std::fprintf(stderr, "sample: not built yet\n"); return 3; }
int case_command(const Args&) { std::fprintf(stderr, "case: not built yet\n"); return 3; }
std::string default_sample_dir() { return {}; }
std::string ensure_default_sample() { return {}; }
}  // namespace crownprep::cli
