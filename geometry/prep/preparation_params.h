#pragma once
// The parameters of a full-crown preparation (stage 9; paper: "Parametric design of full crown
// preparation"), their valid ranges, and the presets: the paper's two design standards and the
// common crown materials with textbook values.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

/// The finish line's section profile. In every case the shoulder width is the horizontal
/// distance (perpendicular to the axis, along the outline normal) from the margin point to the
/// virtual sharp corner where the extended axial wall meets the horizontal plane through the
/// margin point; for a sharp shoulder that corner is the ledge's inner edge itself.
enum class MarginType {
    Shoulder,         ///< a flat ledge perpendicular to the axis, sharp internal angle
    RoundedShoulder,  ///< the ledge's internal angle rounded with `shoulder_radius_mm`
    /// A concave quarter-round: the rounding takes the whole width, so the arc starts at the margin
    /// tangent to the horizontal plane and ends tangent to the axial wall (the "deep chamfer" a
    /// round-end bur cuts; its radius follows from the width and the convergence).
    Chamfer,
};

/// "shoulder", "rounded-shoulder", "chamfer".
const char* to_string(MarginType type);
/// The inverse of to_string; nullopt for an unknown name.
std::optional<MarginType> margin_type_from_string(std::string_view name);

/// Every number a full-crown preparation design depends on. Millimetres and radians.
struct PreparationParams {
    /// Distance along the axis between the original and the prepared occlusal surfaces, mm.
    /// Range [0.5, 3].
    double occlusal_reduction_mm = 2.0;
    /// Horizontal ledge width from the margin to the (virtual) internal corner, perpendicular to
    /// the margin outline (the margin projected on the plane perpendicular to the axis), mm.
    /// Range [0.3, 1.5].
    double shoulder_width_mm = 1.0;
    /// TOTAL occlusal convergence angle, radians: each axial-wall generator leans inward by half of
    /// it from the axis direction, in the plane spanned by the axis and the outline normal.
    /// Range [2°, 20°].
    double convergence_rad = 6.0 * 3.14159265358979323846 / 180.0;
    MarginType margin_type = MarginType::Shoulder;
    /// Internal radius of a RoundedShoulder, mm; ignored otherwise. Range (0, 1.5], and the
    /// rounding must fit the ledge: radius·tan(45° - convergence/4) <= shoulder width.
    double shoulder_radius_mm = 0.5;
    /// Rounding of the axio-occlusal line angle (where the axial wall meets the occlusal surface),
    /// mm; 0 = sharp. Range [0, 1.5].
    double line_angle_radius_mm = 0.0;
    /// The margin moved along the axis on the tooth surface relative to the given (gingival)
    /// margin, mm: + coronal (supragingival), - apical (subgingival). Range [-1, 2].
    double margin_height_mm = 0.0;
    /// Standard deviation of the Gaussian that smooths the reduced occlusal surface (a height
    /// field over the plane perpendicular to the axis), mm: fissures and pits narrower than about
    /// twice this flatten out. 0 = the exact reduction along the axis everywhere. Range [0, 1].
    double fissure_smoothing_mm = 0.08;

    /// Checks every field against its range and the combinations that cannot work (a rounding
    /// wider than the ledge). Errors: InvalidInput naming the field, its value and the range.
    [[nodiscard]] Result<void> validate() const;
};

/// Named starting points for the design. Values and sources are documented in the .cpp.
enum class PreparationPreset {
    PaperStandardA,     ///< paper: 2 mm occlusal, 1 mm shoulder, 6° convergence
    PaperStandardB,     ///< paper: 1 mm occlusal, 0.5 mm shoulder, 4° convergence
    Zirconia,           ///< monolithic zirconia crown
    LithiumDisilicate,  ///< monolithic lithium disilicate crown
    MetalCeramic,       ///< porcelain fused to metal
    FullMetal,          ///< full cast (gold) crown
};

/// The preset's parameters (the unlisted fields keep their defaults: margin height 0).
PreparationParams preparation_preset(PreparationPreset preset);
/// "paper-a", "paper-b", "zirconia", "lithium-disilicate", "metal-ceramic", "full-metal".
const char* to_string(PreparationPreset preset);
/// The inverse of to_string; nullopt for an unknown name.
std::optional<PreparationPreset> preparation_preset_from_string(std::string_view name);
/// All presets in the order of the enum.
std::vector<PreparationPreset> all_preparation_presets();

}  // namespace crownprep::geo
