#include "geometry/laser/tissue_ablation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace crownprep::geo {

const char* to_string(Tissue tissue) {
    return tissue == Tissue::Enamel ? "enamel" : "dentine";
}

Result<void> validate(const MaterialModel& m) {
    const auto check = [](const char* name, const TissueAblation& t) -> Result<void> {
        std::ostringstream msg;
        if (!(std::isfinite(t.threshold_fluence_j_cm2) && t.threshold_fluence_j_cm2 > 0 &&
              t.threshold_fluence_j_cm2 <= 100)) {
            msg << "material model: " << name
                << ".threshold_fluence_j_cm2 = " << t.threshold_fluence_j_cm2
                << " J/cm² is outside (0, 100]";
            return Error{ErrorCode::InvalidInput, msg.str()};
        }
        if (!(std::isfinite(t.penetration_depth_mm) && t.penetration_depth_mm > 0 &&
              t.penetration_depth_mm <= 0.1)) {
            msg << "material model: " << name
                << ".penetration_depth_mm = " << t.penetration_depth_mm
                << " mm is outside (0, 0.1]";
            return Error{ErrorCode::InvalidInput, msg.str()};
        }
        return {};
    };
    if (auto ok = check("enamel", m.enamel); !ok) return ok;
    if (auto ok = check("dentine", m.dentine); !ok) return ok;
    if (!(std::isfinite(m.enamel_thickness_mm) && m.enamel_thickness_mm >= 0)) {
        std::ostringstream msg;
        msg << "material model: enamel_thickness_mm = " << m.enamel_thickness_mm
            << " must be a finite value >= 0";
        return Error{ErrorCode::InvalidInput, msg.str()};
    }
    return {};
}

TrackProfile track_profile(const LaserParameters& laser, const TissueAblation& tissue,
                           double defocus_mm) {
    TrackProfile out;
    const double w0 = 0.5 * laser.spot_diameter_mm;
    const double zr = rayleigh_range_mm(laser);
    const double grow = 1.0 + (defocus_mm / zr) * (defocus_mm / zr);
    const double w2 = w0 * w0 * grow;
    out.beam_radius_mm = std::sqrt(w2);
    const double fluence = peak_fluence_j_cm2(laser) / grow;
    out.log_fluence_ratio = std::log(fluence / tissue.threshold_fluence_j_cm2);
    if (!(out.log_fluence_ratio > 0)) {
        out.log_fluence_ratio = std::min(out.log_fluence_ratio, 0.0);
        return out;
    }
    const double L = out.log_fluence_ratio;
    const double delta = tissue.penetration_depth_mm;
    const double s = pulse_spacing_mm(laser);
    out.radius_mm = std::sqrt(0.5 * L * w2);
    out.coefficient_per_mm = 2.0 * delta / (s * w2);
    out.crater_depth_mm = delta * L;
    out.pulse_volume_mm3 = std::numbers::pi * delta * w2 * L * L / 4.0;
    out.pass_depth_mm = out.pulse_volume_mm3 / (s * line_spacing_mm(laser));
    out.efficiency_mm3_per_j = out.pulse_volume_mm3 / pulse_energy_j(laser);
    return out;
}

}  // namespace crownprep::geo
