#pragma once
// The ultra-short-pulse laser and its scanner, with the published system's values as defaults
// (Yuan et al., "An automatic tooth preparation technique: a preliminary study", Sci Rep 6:25281,
// 2016, and the same group's Photomed Laser Surg 33 (2015), doi 10.1089/pho.2014.3840: 1064 nm,
// 15 ps, 100 kHz, 30 W, 38 um focal spot, 175 mm f-theta lens, 1900 mm/s galvanometer speed, 50 %
// overlap within and between lines, focal step >= 0.1 mm).

#include "geometry/core/result.h"

namespace crownprep::geo {

/// Laser source, beam and scanner. Every length in mm, time in s, angle in rad.
struct LaserParameters {
    double wavelength_nm = 1064.0;  ///< sets the Rayleigh range of the focus
    double pulse_duration_ps =
        15.0;  ///< informational: the material model is for ultra-short pulses
    double repetition_rate_khz = 100.0;  ///< pulses per ms
    double average_power_w = 30.0;       ///< at the tooth; pulse energy = power / rate (300 uJ)
    double spot_diameter_mm = 0.038;     ///< 1/e² intensity diameter at the focus (2·w0)
    double beam_quality_m2 = 1.0;        ///< M²; Rayleigh range = π w0² / (M² λ)
    double scan_speed_mm_s = 1900.0;     ///< galvanometer marking speed (spot speed on the tooth)
    /// Overlap of neighbouring spots and lines, in [0, 1): hatch line spacing =
    /// spot × (1 - overlap). Along a line the pulse spacing is speed / rate (19 um by default,
    /// the same 50 %).
    double overlap = 0.5;
    double layer_step_mm = 0.1;       ///< focal step between layers along the beam
    double jump_speed_mm_s = 5000.0;  ///< galvanometer speed with the laser off (assumed)
    double jump_delay_s = 100e-6;     ///< settling time per jump (assumed)
    double layer_change_s = 0.5;      ///< robot moves the focus one step and settles (assumed)
    double hatch_rotation_rad = 1.1693705988362009;  ///< hatch angle increment per layer (67°)

    bool operator==(const LaserParameters&) const = default;
};

/// Checks every field: finite and within physical ranges (rate 1 Hz-100 MHz, power > 0, spot
/// 1 um-5 mm, speeds > 0, overlap in [0, 0.95], layer step 1 um-5 mm, delays >= 0).
/// Errors: InvalidInput naming the field, its value and the allowed range.
[[nodiscard]] Result<void> validate(const LaserParameters& laser);

/// Hatch line spacing: spot × (1 - overlap), mm.
double line_spacing_mm(const LaserParameters& laser);
/// Distance between consecutive pulses along a line: speed / rate, mm.
double pulse_spacing_mm(const LaserParameters& laser);
/// Energy of one pulse, J.
double pulse_energy_j(const LaserParameters& laser);
/// Peak fluence of the Gaussian spot at the focus, 2E / (π w0²), J/cm².
double peak_fluence_j_cm2(const LaserParameters& laser);
/// Rayleigh range π w0² / (M² λ), mm (1.07 mm for the defaults: the focus depth far exceeds
/// the 0.1 mm layer step, so the ablation follows the surface, not the focal plane).
double rayleigh_range_mm(const LaserParameters& laser);

}  // namespace crownprep::geo
