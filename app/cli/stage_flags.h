#pragma once
// The parameter table's CLI flags for the per-stage commands: each command accepts the flags of
// its stage's parameters (parameters.h), checked against the same ranges as the case file.

#include <cmath>
#include <set>
#include <string>

#include "app/case/parameters.h"
#include "app/case/stage_id.h"
#include "app/cli/args.h"
#include "geometry/evaluate/design_values.h"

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

/// Copies a DESIGN.json's targets (read_design_json) into a stage's inputs, which hold them as
/// design_occlusal_mm, design_shoulder_mm and design_convergence_deg (degrees).
template <class StageInputs>
void set_design_targets(StageInputs& in, const geo::DesignValues& design) {
    in.design_occlusal_mm = design.occlusal_reduction_mm;
    in.design_shoulder_mm = design.shoulder_width_mm;
    if (design.convergence_rad) in.design_convergence_deg = *design.convergence_rad * 180.0 / M_PI;
}

}  // namespace crownprep::cli
