#pragma once
// The parameter table's CLI flags for the per-stage commands: each command accepts the flags of
// its stage's parameters (parameters.h), checked against the same ranges as the case file.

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

}  // namespace crownprep::cli
