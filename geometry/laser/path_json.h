#pragma once
// PATH.json: a LaserPath as text and back (mm, scan frame). The layout:
//   {"format": "crownprep-laser-path", "version": 1, "units": "mm", "frame": "scan",
//    "parameters": {<LaserParameters fields>, "material": {"enamel": {...}, "dentine": {...},
//                   "enamel_thickness_mm": ..}},
//    "time_s": .., "length_mm": .., "volume_mm3": .., "pulses": .., "direction": [x,y,z],
//    "marking_time_s", "jump_time_s", "layer_change_time_s", "jump_length_mm", "jumps", "passes",
//    "unreachable_mm3", "predicted_residual_mm3",
//    "layers": [{"index": .., "focus": [x,y,z], "direction": [x,y,z], "passes": ..,
//                "hatch_angle_rad": .., "mark_speed_mm_s": .., "jump_speed_mm_s": ..,
//                "polylines": [{"laser": true, "contour": true, "passes": [first, last, step],
//                               "points": [[x,y,z], ...]}, ...]}, ...]}
// "contour" appears only on contours; "passes" is [first, last] with a step of 1 or [first,
// last, step]; a polyline without "passes" runs in every pass of its layer; parameters missing
// from the file take their defaults. Coordinates are written to 1 nm.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/core/result.h"
#include "geometry/laser/laser_path.h"

namespace crownprep::geo {

/// The path as PATH.json text (the totals written are summarize_path's).
std::string path_to_json(const LaserPath& path);

/// Parses PATH.json text; the totals are recomputed from the layers (summarize_path), not read.
/// Members may come in any order; unknown ones are skipped. A pull reader (JsonReader): a
/// molar's 100 MB job reads in about half a second, with no tree of the document built.
/// Errors: InvalidInput (not JSON, wrong format tag or version, a field of the wrong type or out
/// of range, naming its place as "layers[3].polylines[5].points[2]"; see validate_path).
[[nodiscard]] Result<LaserPath> path_from_json(std::string_view text);

/// The largest PATH.json read_path_file accepts: a whole molar's job is ~100 MB (a few million
/// points); the limit refuses a file that is not one before reading it.
inline constexpr std::uintmax_t kMaxPathFileBytes = std::uintmax_t(1) << 30;

/// Reads and parses a PATH.json file. Errors: Io (missing, unreadable), InvalidInput (over
/// kMaxPathFileBytes, or path_from_json's, prefixed with the file's name).
[[nodiscard]] Result<LaserPath> read_path_file(const std::filesystem::path& file);

}  // namespace crownprep::geo
