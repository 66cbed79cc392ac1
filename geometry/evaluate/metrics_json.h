#pragma once
// METRICS.json and DESIGN.json: the evaluation as the JSON text `crownprep evaluate --out` writes
// (and `crownprep run` as evaluation.json), and the design targets it reads.
//
// METRICS.json, for each of "occlusal_reduction_mm", "shoulder_width_mm", "convergence_deg":
//   {"values": [...], "mean": .., "sd": .., "min": .., "max": ..,
//    "design": .., "error": {"mean": .., "sd": .., "min": .., "max": ..}}   (design, error: with a
//    design)
// ("sd" is the sample standard deviation; "error" summarises |value − design|; a statistic of no
// values is null.) Beside them: "circumference" (the same every circumference step, and the wall
// angles), "axis", "sections" (every section's features), "occlusal_thickness_mm",
// "reduction_thickness_mm", "undercut", "margin", "volume", "pulp" (with a pulp), "warnings".
// DESIGN.json: {"occlusal_reduction_mm": 2.0, "shoulder_width_mm": 1.0, "convergence_deg": 6.0}.

#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/design_values.h"
#include "geometry/evaluate/evaluation.h"

namespace crownprep::geo {

/// The METRICS.json text of an evaluation (UTF-8, indented by `indent` spaces, -1 for one line).
std::string metrics_json(const Evaluation& evaluation, int indent = 2);

/// Parses DESIGN.json text. Any of the three keys may be absent, but not all; unknown keys are
/// reported in `report` (a design file may carry other tools' parameters) and otherwise ignored.
/// `source` names the text in messages (a file name).
/// Errors: InvalidInput (not JSON, with the parse position; not an object; a value that is not a
/// finite number or is out of range: occlusal reduction and shoulder width in [0, 10] mm,
/// convergence in (−90°, 90°); none of the three keys).
[[nodiscard]] Result<DesignValues> parse_design_json(std::string_view text,
                                                     Report* report = nullptr,
                                                     std::string_view source = "DESIGN.json");

/// Reads and parses a DESIGN.json file. Errors: Io (cannot be read), as parse_design_json.
[[nodiscard]] Result<DesignValues> read_design_json(const std::filesystem::path& path,
                                                    Report* report = nullptr);

/// The DESIGN.json text of design values (the keys present). Degrees for the convergence.
std::string design_json(const DesignValues& design);

}  // namespace crownprep::geo
