#pragma once
// The case: one source of truth for inputs, picks, parameters and outputs (DESIGN.md).
// Saved as versioned JSON (`case.json`); relative paths resolve against the case file's folder.

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::app {

namespace geo = crownprep::geo;

inline constexpr int kCaseFormatVersion = 1;

enum class MarginType { Shoulder, Chamfer, RoundedShoulder };

/// What the case is made from. Paths are absolute after loading (resolved against the case's folder).
struct CaseInputs {
    std::filesystem::path scan;      ///< dental model scan (STL/PLY/OBJ/OFF/glTF), required
    std::filesystem::path cbct;      ///< DICOM series folder; empty when a CT mesh is given instead
    std::filesystem::path ct_mesh;   ///< reconstructed CT tooth mesh; optional
    std::filesystem::path truth;     ///< ground truth (sample cases only); optional
};

/// The user's picks. Points are in mm; `registration_scan` in the scan frame, `registration_ct` in
/// CT patient coordinates.
struct CasePicks {
    std::vector<Eigen::Vector3d> registration_scan;
    std::vector<Eigen::Vector3d> registration_ct;
    std::vector<Eigen::Vector3d> margin;             ///< gingival-margin picks on the scan
    std::optional<Eigen::Vector3d> axis_origin;      ///< geodesic origin on the crown
    std::optional<Eigen::Vector3d> segmentation_seed;///< CT seed in patient coordinates
};

/// Design and processing parameters, with the paper's first standard as defaults.
struct CaseParameters {
    double occlusal_reduction_mm = 2.0;   ///< [0.3, 4]
    double shoulder_width_mm = 1.0;       ///< [0.2, 2.5]
    double convergence_deg = 6.0;         ///< total occlusal convergence, [0, 30]
    MarginType margin_type = MarginType::Shoulder;
    double line_angle_radius_mm = 0.3;    ///< internal line-angle rounding, [0, 1.5]
    double margin_height_mm = 0.0;        ///< margin relative to the gingiva (+ supragingival), [-2, 2]
    double iso_hu = 1000.0;               ///< tooth iso-surface, HU, [-1000, 4000]
    int axis_layers = 10;                 ///< geodesic layers for the long axis, [3, 100]
};

struct CaseOutputs {
    std::filesystem::path dir = "out";    ///< folder for everything the pipeline writes
};

struct Case {
    std::string name = "untitled";
    CaseInputs inputs;
    CasePicks picks;
    CaseParameters parameters;
    CaseOutputs outputs;
    std::filesystem::path file;           ///< where it was loaded from / will be saved to
};

/// Reads and validates a case file. Unknown versions, missing required fields, wrong types and
/// out-of-range values are errors naming the JSON field ("parameters.shoulder_width_mm: ...").
/// Input files are checked to exist. Errors: Io, InvalidInput, Unsupported (newer version).
[[nodiscard]] geo::Result<Case> load_case(const std::filesystem::path& file);

/// Parses a case from JSON text; `base_dir` resolves relative paths. Does not check files exist.
[[nodiscard]] geo::Result<Case> parse_case(const std::string& json_text,
                                           const std::filesystem::path& base_dir);

/// Serialises a case; paths are written relative to `base_dir` when they lie below it.
std::string case_to_json(const Case& c, const std::filesystem::path& base_dir);

/// Writes the case atomically to `file` (paths relative to its folder). Errors: Io.
[[nodiscard]] geo::Result<void> save_case(const Case& c, const std::filesystem::path& file);

const char* to_string(MarginType t);

}  // namespace crownprep::app
