#include "geometry/laser/laser_parameters.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

namespace crownprep::geo {

namespace {

Result<void> check_range(const char* field, double value, double lo, double hi, const char* unit) {
    if (std::isfinite(value) && value >= lo && value <= hi) return {};
    std::ostringstream msg;
    msg << "laser parameters: " << field << " = " << value << " " << unit << " is outside [" << lo
        << ", " << hi << "] " << unit;
    return Error{ErrorCode::InvalidInput, msg.str()};
}

}  // namespace

Result<void> validate(const LaserParameters& p) {
    struct Check {
        const char* field;
        double value, lo, hi;
        const char* unit;
    };
    const Check checks[] = {
        {"wavelength_nm", p.wavelength_nm, 100.0, 20000.0, "nm"},
        {"pulse_duration_ps", p.pulse_duration_ps, 1e-3, 1e6, "ps"},
        {"repetition_rate_khz", p.repetition_rate_khz, 1e-3, 1e5, "kHz"},
        {"average_power_w", p.average_power_w, 1e-6, 1e4, "W"},
        {"spot_diameter_mm", p.spot_diameter_mm, 1e-3, 5.0, "mm"},
        {"beam_quality_m2", p.beam_quality_m2, 1.0, 100.0, ""},
        {"scan_speed_mm_s", p.scan_speed_mm_s, 1e-3, 1e5, "mm/s"},
        {"overlap", p.overlap, 0.0, 0.95, ""},
        {"layer_step_mm", p.layer_step_mm, 1e-3, 5.0, "mm"},
        {"jump_speed_mm_s", p.jump_speed_mm_s, 1e-3, 1e6, "mm/s"},
        {"jump_delay_s", p.jump_delay_s, 0.0, 1.0, "s"},
        {"layer_change_s", p.layer_change_s, 0.0, 600.0, "s"},
        {"hatch_rotation_rad", p.hatch_rotation_rad, -2 * std::numbers::pi, 2 * std::numbers::pi,
         "rad"},
    };
    for (const Check& c : checks)
        if (auto ok = check_range(c.field, c.value, c.lo, c.hi, c.unit); !ok) return ok;
    // A pulse spacing far beyond the spot leaves separate holes, not a groove: the track model
    // (a continuous line of craters) would not hold.
    if (pulse_spacing_mm(p) > 2.0 * p.spot_diameter_mm) {
        std::ostringstream msg;
        msg << "laser parameters: pulse spacing speed/rate = " << pulse_spacing_mm(p) * 1000
            << " um exceeds twice the spot (" << p.spot_diameter_mm * 1000
            << " um): lower scan_speed_mm_s or raise repetition_rate_khz";
        return Error{ErrorCode::InvalidInput, msg.str()};
    }
    return {};
}

double line_spacing_mm(const LaserParameters& p) {
    return p.spot_diameter_mm * (1.0 - p.overlap);
}

double pulse_spacing_mm(const LaserParameters& p) {
    return p.scan_speed_mm_s / (p.repetition_rate_khz * 1000.0);
}

double pulse_energy_j(const LaserParameters& p) {
    return p.average_power_w / (p.repetition_rate_khz * 1000.0);
}

double peak_fluence_j_cm2(const LaserParameters& p) {
    const double w0_cm = 0.5 * p.spot_diameter_mm * 0.1;
    return 2.0 * pulse_energy_j(p) / (std::numbers::pi * w0_cm * w0_cm);
}

double rayleigh_range_mm(const LaserParameters& p) {
    const double w0 = 0.5 * p.spot_diameter_mm;
    return std::numbers::pi * w0 * w0 / (p.beam_quality_m2 * p.wavelength_nm * 1e-6);
}

}  // namespace crownprep::geo
