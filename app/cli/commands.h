#pragma once
// The CLI subcommands. Each takes its arguments (after the subcommand name) and returns the exit
// code: 0 ok, 1 usage error, 2 bad input, 3 algorithm failure (4: stopped by the time limit,
// app/cli/time_limit.h). None opens a window.

#include <string>
#include <vector>

namespace crownprep::cli {

using Args = std::vector<std::string>;

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitFailure = 3;
inline constexpr int kExitTimeLimit = 4;

int info_command(const Args& args);    ///< crownprep info FILE|DIR
int sample_command(const Args& args);  ///< crownprep sample --out DIR [--seed N]
int case_command(const Args& args);    ///< crownprep case check CASE.json
int reconstruct_command(const Args& args);  ///< crownprep reconstruct --dicom DIR --out TOOTH.stl ...
int register_command(const Args& args);  ///< crownprep register --moving CT.stl --fixed SCAN.stl ...
int fuse_command(const Args& args);      ///< crownprep fuse --ct CT.stl --scan SCAN.stl --transform T.json ...
int margin_command(const Args& args);    ///< crownprep margin --mesh MESH --points ... --out MARGIN.json
int axis_command(const Args& args);      ///< crownprep axis --mesh MESH --origin x,y,z --out AXIS.json
int design_command(const Args& args);    ///< crownprep design --tooth T --margin M --axis A --out PREP.stl
int evaluate_command(const Args& args);  ///< crownprep evaluate --before O --after P --out METRICS.json
int study_command(const Args& args);     ///< crownprep study --out DIR [--cases N] [--real DIR]
int laser_command(const Args& args);     ///< crownprep laser --before O --after P --axis A --out PATH.json
int ablate_command(const Args& args);    ///< crownprep ablate --tooth O --path PATH.json --out RESULT.stl
int run_command(const Args& args);       ///< crownprep run CASE.json --out DIR [--until STAGE]

/// Folder where the built-in sample case lives (generated on first use): $XDG_CACHE_HOME or
/// ~/.cache, then crownprep/sample-seed-1.
std::string default_sample_dir();
/// Generates the built-in sample case into default_sample_dir() unless it is already there;
/// returns the case.json path, or an empty string with a message on stderr.
std::string ensure_default_sample();

}  // namespace crownprep::cli
