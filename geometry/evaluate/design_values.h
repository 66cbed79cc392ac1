#pragma once
// DesignValues: what a preparation was asked to be (the paper's three parameters), read from a
// case, a study standard or a DESIGN.json file, and compared against what the evaluator measures.

#include <optional>

namespace crownprep::geo {

/// The design targets of a full-crown preparation. Any of them may be absent (then the evaluator
/// reports values without errors for it).
struct DesignValues {
    std::optional<double> occlusal_reduction_mm;  ///< depth along the long axis, mm
    std::optional<double> shoulder_width_mm;      ///< ledge width perpendicular to the axis, mm
    std::optional<double> convergence_rad;        ///< total angle between opposite axial walls, rad

    bool empty() const { return !occlusal_reduction_mm && !shoulder_width_mm && !convergence_rad; }
};

}  // namespace crownprep::geo
