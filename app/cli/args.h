#pragma once
// A small, strict argument parser for the subcommands: `--key value`, `--flag`, positionals.
// Unknown options are usage errors that name the option.

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "geometry/core/result.h"

namespace crownprep::cli {

struct ParsedArgs {
    std::map<std::string, std::string> options;  ///< "--out" -> "DIR"
    std::set<std::string> flags;                 ///< "--force"
    std::vector<std::string> positional;

    bool has(const std::string& name) const { return options.count(name) || flags.count(name); }
    std::optional<std::string> get(const std::string& name) const;
};

/// Parses `args`; `with_value` lists options that take a value, `flags` those that do not.
/// Errors: InvalidInput naming the unknown option or the option missing its value.
[[nodiscard]] geo::Result<ParsedArgs> parse_args(const Args& args,
                                                 const std::set<std::string>& with_value,
                                                 const std::set<std::string>& flags);

/// Parses "x,y,z" (mm). Errors: InvalidInput naming `what`.
[[nodiscard]] geo::Result<std::array<double, 3>> parse_xyz(const std::string& text,
                                                           const std::string& what);

/// Parses a non-negative integer. Errors: InvalidInput naming `what`.
[[nodiscard]] geo::Result<unsigned long long> parse_count(const std::string& text,
                                                          const std::string& what);

/// Prints "crownprep CMD: message" on stderr and returns `code`.
int fail(const std::string& command, const std::string& message, int code);

/// The exit code for an error: 2 (bad input) for Io, InvalidInput, Unsupported and NotFound;
/// 3 (algorithm failure) for the rest. The one mapping every command uses.
int exit_code_for(const geo::Error& e);
/// fail() with the exit code exit_code_for(e).
int fail(const std::string& command, const geo::Error& e);

/// Refuses an output path that would overwrite an input or write inside an input folder (a
/// DICOM series): "--out 'scan.stl' is the input --mesh; choose another file". `inputs` pairs a
/// flag name with its path. Errors: InvalidInput.
[[nodiscard]] geo::Result<void> check_output(
    const std::string& out_flag, const std::filesystem::path& out,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs);

/// The outputs of one command (flag, path; an empty path is skipped) checked together: each by
/// check_output against `inputs`, and no two naming the same file ("--crown 'a.stl' is also
/// --rest"), so one output never replaces another; each output's folder must exist and the
/// output must not be a folder. Errors: InvalidInput, Io (the folder is missing).
[[nodiscard]] geo::Result<void> check_outputs(
    const std::vector<std::pair<std::string, std::filesystem::path>>& outputs,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs);

/// check_output for an output folder that the command writes into or replaces (run, sample,
/// study): also refuses a folder that holds one of the inputs ("--out '.' holds the input
/// CASE.json 'case.json'"), since replacing it would delete the input. Errors: InvalidInput.
[[nodiscard]] geo::Result<void> check_output_folder(
    const std::string& out_flag, const std::filesystem::path& out,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs);

/// What to do with a file crownprep cannot read, by its kind ("; it is a ZIP archive: unpack it
/// and give the folder"), or "" when there is nothing more to say. Starts with "; ".
std::string unreadable_hint(const std::filesystem::path& file);

/// Parses a number in [lo, hi]. Errors: InvalidInput naming `what`.
[[nodiscard]] geo::Result<double> parse_number(const std::string& text, const std::string& what,
                                               double lo, double hi);
/// Parses "x,y,z;x,y,z;..." (mm). Errors: InvalidInput naming `what` and the point.
[[nodiscard]] geo::Result<std::vector<Eigen::Vector3d>> parse_points(const std::string& text,
                                                                     const std::string& what);

}  // namespace crownprep::cli
