#pragma once
// The case: the document a clinician edits and saves (DESIGN.md, "One source of truth"): inputs,
// picks, orientation, parameters, view and where the results go. Saved as versioned JSON
// (`case.json`); relative paths resolve against the case file's folder. Version 1 files (before
// the parameter table and the frames) still read.

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "app/case/frames.h"
#include "app/case/parameters.h"
#include "geometry/core/result.h"

namespace crownprep::app {

namespace geo = crownprep::geo;

inline constexpr int kCaseFormatVersion = 2;

/// What the case is made from. Paths are absolute after loading (resolved against the case's folder).
struct CaseInputs {
    std::filesystem::path scan;     ///< dental model scan (STL/PLY/OBJ/OFF/glTF), required
    std::filesystem::path cbct;     ///< DICOM series folder or NRRD/NIfTI volume; optional
    std::filesystem::path ct_mesh;  ///< a CT tooth mesh (CT frame) instead of segmenting the CBCT
    /// A closed tooth mesh already in the scan frame (crown + root, or a closed crown): used as
    /// the tooth to prepare instead of registering and fusing a CT tooth.
    std::filesystem::path tooth;
    std::filesystem::path truth;  ///< ground truth (sample cases only); optional
    bool operator==(const CaseInputs&) const = default;
};

/// The user's picks, each in the frame its type names (app/case/frames.h).
struct CasePicks {
    std::vector<ScanPoint> registration_scan;   ///< on the scan
    std::vector<CtPoint> registration_ct;       ///< on the CT tooth, same order
    std::vector<ScanPoint> margin;              ///< gingival-margin picks on the scan, in order
    std::optional<ScanPoint> axis_origin;       ///< geodesic origin on the crown
    std::optional<CtPoint> segmentation_seed;   ///< a point inside the tooth in the CBCT
    bool operator==(const CasePicks&) const = default;
};

/// Which way is occlusal in the scan frame. Unset: estimated from the scan when it loads.
struct CaseOrientation {
    std::optional<Eigen::Vector3d> occlusal;  ///< unit, scan frame
    bool operator==(const CaseOrientation&) const = default;
};

/// How the window looked when the case was saved (restored on reopening).
struct CaseView {
    bool has_camera = false;
    std::array<double, 3> target{0, 0, 0};       ///< mm, scan frame
    double distance_mm = 30;
    std::array<double, 4> orientation{1, 0, 0, 0};  ///< camera-to-world quaternion w, x, y, z
    std::string tool = "view";                      ///< the active tool's key
    std::map<std::string, bool> visible;            ///< object name -> shown
    bool operator==(const CaseView&) const = default;
};

struct CaseOutputs {
    std::filesystem::path dir = "out";  ///< folder for the results the plan saves
    bool operator==(const CaseOutputs&) const = default;
};

struct Case {
    std::string name = "untitled";
    CaseInputs inputs;
    CasePicks picks;
    CaseOrientation orientation;
    ParameterValues parameters;
    CaseView view;
    CaseOutputs outputs;
    std::filesystem::path file;  ///< where it was loaded from / will be saved to (not written)
    /// Equal documents: everything but `file`.
    bool same_document(const Case& o) const;
};

/// Reads and validates a case file. Unknown versions, missing required fields, wrong types,
/// unknown or out-of-range parameters are errors naming the JSON field
/// ("parameters.shoulder_width_mm: value 7 is out of range [0.3, 1.5] mm"). Input files are
/// checked to exist. Errors: Io, InvalidInput, Unsupported (newer version).
[[nodiscard]] geo::Result<Case> load_case(const std::filesystem::path& file);

/// Parses a case from JSON text; `base_dir` resolves relative paths. Does not check files exist.
[[nodiscard]] geo::Result<Case> parse_case(const std::string& json_text,
                                           const std::filesystem::path& base_dir);

/// Serialises a case; paths are written relative to `base_dir` when they lie below it.
std::string case_to_json(const Case& c, const std::filesystem::path& base_dir);

/// Writes the case atomically to `file` (paths relative to its folder). Errors: Io.
[[nodiscard]] geo::Result<void> save_case(const Case& c, const std::filesystem::path& file);

}  // namespace crownprep::app
