#pragma once
// The parameter table's CLI flags for the per-stage commands: each command accepts the flags of
// its stage's parameters (parameters.h), checked against the same ranges as the case file.

#include <cmath>
#include <set>
#include <string>

#include "app/case/parameters.h"
#include "app/case/stage_id.h"
#include "app/cli/args.h"

namespace crownprep::cli {

/// The flags of the parameters whose stage is `stage` ("--iso", "--enamel", ...).
std::set<std::string> parameter_flags(app::StageId stage);
/// "  --iso HU   Iso-value of ... (200..3000, default 1000)" lines for a usage text.
std::string parameter_flags_help(app::StageId stage);
/// Sets every given flag of `stage` in `values`. Errors: InvalidInput naming the flag.
[[nodiscard]] geo::Result<void> read_parameter_flags(const ParsedArgs& args, app::StageId stage,
                                                     app::ParameterValues& values);

/// The names of the presets of `kind`, comma-separated (for usage texts and messages).
std::string preset_names(app::PresetKind kind);
/// Applies `--preset NAME` (when given) to `values`. Errors: InvalidInput naming the unknown
/// preset and the known ones.
[[nodiscard]] geo::Result<void> apply_preset_flag(const ParsedArgs& args, app::PresetKind kind,
                                                  app::ParameterValues& values);

}  // namespace crownprep::cli
