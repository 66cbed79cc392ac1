#include "geometry/prep/preparation_params.h"

#include <cmath>
#include <cstdio>

namespace crownprep::geo {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::string fmt(double v, const char* f = "%.3g") {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

Error bad(const std::string& field, double value, const std::string& unit, const std::string& range,
          const std::string& hint = {}) {
    std::string msg =
        "preparation parameters: " + field + " = " + fmt(value) + unit + " is outside " + range;
    if (!hint.empty()) msg += "; " + hint;
    return make_error(ErrorCode::InvalidInput, msg);
}

bool in(double v, double lo, double hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
}

}  // namespace

const char* to_string(MarginType type) {
    switch (type) {
        case MarginType::Shoulder:
            return "shoulder";
        case MarginType::RoundedShoulder:
            return "rounded-shoulder";
        case MarginType::Chamfer:
            return "chamfer";
    }
    return "shoulder";
}

std::optional<MarginType> margin_type_from_string(std::string_view name) {
    for (MarginType t : {MarginType::Shoulder, MarginType::RoundedShoulder, MarginType::Chamfer})
        if (name == to_string(t)) return t;
    return std::nullopt;
}

Result<void> PreparationParams::validate() const {
    if (!in(occlusal_reduction_mm, 0.5, 3.0))
        return bad("occlusal_reduction_mm", occlusal_reduction_mm, " mm", "[0.5, 3] mm");
    if (!in(shoulder_width_mm, 0.3, 1.5))
        return bad("shoulder_width_mm", shoulder_width_mm, " mm", "[0.3, 1.5] mm");
    // A small tolerance keeps a value typed in degrees (2 * pi / 180) inside its own bounds.
    if (!in(convergence_rad, 2.0 * kDeg - 1e-12, 20.0 * kDeg + 1e-12))
        return bad("convergence_rad", convergence_rad,
                   " rad (" + fmt(convergence_rad / kDeg) + "°)",
                   "[2°, 20°] (total occlusal convergence)");
    if (margin_type != MarginType::Shoulder && margin_type != MarginType::RoundedShoulder &&
        margin_type != MarginType::Chamfer)
        return make_error(ErrorCode::InvalidInput, "preparation parameters: unknown margin_type");
    if (margin_type == MarginType::RoundedShoulder) {
        if (!(std::isfinite(shoulder_radius_mm) && shoulder_radius_mm > 0.0 &&
              shoulder_radius_mm <= 1.5))
            return bad("shoulder_radius_mm", shoulder_radius_mm, " mm", "(0, 1.5] mm",
                       "use margin_type shoulder for a sharp internal angle");
        // The rounding's tangent point on the ledge lies radius·tan(45° - half convergence / 2)
        // inside the virtual corner; it must not pass the margin (that would be a chamfer).
        const double tangent = shoulder_radius_mm * std::tan(0.25 * kPi - 0.25 * convergence_rad);
        if (tangent > shoulder_width_mm + 1e-12)
            return make_error(
                ErrorCode::InvalidInput,
                "preparation parameters: shoulder_radius_mm = " + fmt(shoulder_radius_mm) +
                    " mm does not fit a " + fmt(shoulder_width_mm) +
                    " mm shoulder (the rounding needs " + fmt(tangent) +
                    " mm of ledge); use at most " +
                    fmt(shoulder_width_mm / std::tan(0.25 * kPi - 0.25 * convergence_rad), "%.3f") +
                    " mm or margin_type chamfer");
    }
    if (!in(line_angle_radius_mm, 0.0, 1.5))
        return bad("line_angle_radius_mm", line_angle_radius_mm, " mm", "[0, 1.5] mm");
    if (!in(margin_height_mm, -1.0, 2.0))
        return bad("margin_height_mm", margin_height_mm, " mm",
                   "[-1, 2] mm (+ coronal, - subgingival)");
    if (!in(fissure_smoothing_mm, 0.0, 1.0))
        return bad("fissure_smoothing_mm", fissure_smoothing_mm, " mm", "[0, 1] mm");
    return {};
}

// Preset values. Sources (textbook figures; where a source gives a range, the value chosen is
// said next to the case below):
//  [S] Shillingburg et al., Fundamentals of Fixed Prosthodontics, 4th ed. (2012): full metal
//      crown 1.5 mm functional / 1.0 mm non-functional cusp reduction and a 0.5 mm chamfer;
//      metal-ceramic 1.5-2.0 mm occlusal and a 1.0-1.5 mm facial shoulder; 6° total taper as
//      the ideal.
//  [R] Rosenstiel, Land, Fujimoto, Contemporary Fixed Prosthodontics, 5th ed. (2016): all-ceramic
//      crowns 1.5-2.0 mm occlusal, a 1.0 mm rounded shoulder or heavy chamfer and rounded
//      internal line angles; monolithic zirconia 1.0-1.5 mm occlusal, 0.5-1.0 mm chamfer.
//  [G] Goodacre, Campagni, Aquilino, J Prosthet Dent 85:363 (2001): 10-20° total occlusal
//      convergence recommended as achievable; 4-6° is the textbook ideal.
// Convergence: 6° for the metal crowns ([S]'s ideal) and 8° for the ceramics (a choice inside the
// 6-10° the clinical guides quote). Line angles: the ceramics get 0.5 mm rounding ([R]: a sharp
// internal angle concentrates stress in a brittle crown; the radius is our choice); metal crowns
// are left sharp, which [S] allows.
PreparationParams preparation_preset(PreparationPreset preset) {
    PreparationParams p;
    p.margin_height_mm = 0.0;
    switch (preset) {
        case PreparationPreset::PaperStandardA:  // the paper's first standard
            p.occlusal_reduction_mm = 2.0;
            p.shoulder_width_mm = 1.0;
            p.convergence_rad = 6.0 * kDeg;
            p.margin_type = MarginType::Shoulder;
            p.line_angle_radius_mm = 0.0;
            break;
        case PreparationPreset::PaperStandardB:  // the paper's second standard
            p.occlusal_reduction_mm = 1.0;
            p.shoulder_width_mm = 0.5;
            p.convergence_rad = 4.0 * kDeg;
            p.margin_type = MarginType::Shoulder;
            p.line_angle_radius_mm = 0.0;
            break;
        case PreparationPreset::Zirconia:  // [R]: 1.0-1.5 occlusal (1.5), 0.5-1.0 chamfer (0.75)
            p.occlusal_reduction_mm = 1.5;
            p.shoulder_width_mm = 0.75;
            p.convergence_rad = 8.0 * kDeg;
            p.margin_type = MarginType::Chamfer;
            p.line_angle_radius_mm = 0.5;
            break;
        case PreparationPreset::LithiumDisilicate:  // [R]: 1.5-2.0 occlusal (1.5), 1.0 rounded
                                                    // shoulder
            p.occlusal_reduction_mm = 1.5;
            p.shoulder_width_mm = 1.0;
            p.convergence_rad = 8.0 * kDeg;
            p.margin_type = MarginType::RoundedShoulder;
            p.shoulder_radius_mm = 0.5;
            p.line_angle_radius_mm = 0.5;
            break;
        case PreparationPreset::MetalCeramic:  // [S]: 1.5-2.0 occlusal (2.0), 1.2 mm shoulder
            p.occlusal_reduction_mm = 2.0;
            p.shoulder_width_mm = 1.2;
            p.convergence_rad = 6.0 * kDeg;
            p.margin_type = MarginType::Shoulder;
            p.line_angle_radius_mm = 0.0;
            break;
        case PreparationPreset::FullMetal:  // [S]: 1.5 functional cusp, 0.5 mm chamfer
            p.occlusal_reduction_mm = 1.5;
            p.shoulder_width_mm = 0.5;
            p.convergence_rad = 6.0 * kDeg;
            p.margin_type = MarginType::Chamfer;
            p.line_angle_radius_mm = 0.0;
            break;
    }
    return p;
}

const char* to_string(PreparationPreset preset) {
    switch (preset) {
        case PreparationPreset::PaperStandardA:
            return "paper-a";
        case PreparationPreset::PaperStandardB:
            return "paper-b";
        case PreparationPreset::Zirconia:
            return "zirconia";
        case PreparationPreset::LithiumDisilicate:
            return "lithium-disilicate";
        case PreparationPreset::MetalCeramic:
            return "metal-ceramic";
        case PreparationPreset::FullMetal:
            return "full-metal";
    }
    return "paper-a";
}

std::vector<PreparationPreset> all_preparation_presets() {
    return {PreparationPreset::PaperStandardA, PreparationPreset::PaperStandardB,
            PreparationPreset::Zirconia,       PreparationPreset::LithiumDisilicate,
            PreparationPreset::MetalCeramic,   PreparationPreset::FullMetal};
}

std::optional<PreparationPreset> preparation_preset_from_string(std::string_view name) {
    for (PreparationPreset p : all_preparation_presets())
        if (name == to_string(p)) return p;
    return std::nullopt;
}

}  // namespace crownprep::geo
