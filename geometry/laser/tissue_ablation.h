#pragma once
// How much enamel and dentine one laser pulse, one line of pulses and one hatch pass remove: the
// logarithmic ablation law for a Gaussian beam, d(r) = δ · ln(F(r) / F_th) where F(r) > F_th,
// F(r) = F0 · exp(-2 r² / w²) (Preuss, Demchuk, Stuke, Appl Phys A 61, 1995; Neuenschwander et
// al., "Processing of metals and dielectric materials with ps-laserpulses", Proc SPIE 7584, 2010).
//
// Consequences used throughout geometry/laser (w = beam radius at the surface, L = ln(F0/F_th)):
//   crater:       d(r) = (2δ/w²)(R² - r²), a paraboloid of depth δL and radius R = w·sqrt(L/2);
//   pulse volume: V = π δ w² L² / 4;  efficiency V/E = (δ / 2F0) L², largest at F0 = e²·F_th,
//                 where it equals 2δ / (e² F_th) (Neuenschwander 2010);
//   one line of pulses spaced s (a track), continuous approximation, across offset y:
//                 D(y) = (2δ / (s w²)) ∫ (R² - y² - u²) du over the pulses' extent
//                 = (8δ / (3 s w²)) (R² - y²)^{3/2} away from the ends;
//   a hatch pass (lines spaced h): mean depth V / (s h).
//
// Default material constants. Chen et al. (J Biomed Opt 20(2):028004, 2015, femtosecond laser on
// human enamel and dentine) measured the efficiency maxima 0.009 mm³/J at 7.59 J/cm² (enamel) and
// 0.020 mm³/J at 6.51 J/cm² (dentine). Reading their fluence as the peak fluence and their maxima
// as the log law's e²·F_th optimum gives F_th = F_opt / e² and δ = η_max · F_opt / 2:
//   enamel  F_th = 1.03 J/cm², δ = 0.34 um;   dentine F_th = 0.88 J/cm², δ = 0.65 um.
// These thresholds are of the order reported for ultra-short-pulse ablation of dental hard
// tissue (Daskalova, Bashir, Husinsky, Appl Surf Sci 257, 2010: dentine modified from 1.3-2.1
// J/cm² with 800 nm femtosecond pulses; ours are lower), and at the published 300 uJ pulses
// (53 J/cm² peak) they give 0.005 mm³/J in enamel: 4.2 um per pass in enamel, 8.6 um in dentine
// at 19 um x 19 um pulse spacing. They are femtosecond (400 fs) figures used for a 15 ps laser;
// thresholds of picosecond pulses are somewhat higher, so the removal rates are upper bounds.
// Incidence angle, plasma shielding and heat accumulation are not modelled.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "geometry/core/result.h"
#include "geometry/laser/laser_parameters.h"

namespace crownprep::geo {

enum class Tissue : std::uint8_t { Enamel = 0, Dentine = 1 };

/// "enamel" / "dentine".
const char* to_string(Tissue tissue);

/// Log-law constants of one tissue.
struct TissueAblation {
    double threshold_fluence_j_cm2 = 1.0;  ///< F_th, J/cm²
    double penetration_depth_mm = 5e-4;    ///< δ, the effective optical penetration depth, mm

    bool operator==(const TissueAblation&) const = default;
};

/// Enamel and dentine, and where the enamel lies when no enamel mesh is given.
struct MaterialModel {
    TissueAblation enamel{7.59 / 7.38905609893065, 0.009 * 0.0759 / 2.0};   ///< Chen et al. 2015
    TissueAblation dentine{6.51 / 7.38905609893065, 0.020 * 0.0651 / 2.0};  ///< Chen et al. 2015
    /// Without an enamel mesh, tooth material within this distance (mm) of the original outer
    /// surface is enamel, the rest dentine (0: all dentine; the sample molar's occlusal enamel
    /// is 1.5 mm). It is not thinned towards the cemento-enamel junction.
    double enamel_thickness_mm = 1.5;

    const TissueAblation& operator[](Tissue t) const {
        return t == Tissue::Enamel ? enamel : dentine;
    }
    bool operator==(const MaterialModel&) const = default;
};

/// Errors: InvalidInput (a threshold not in (0, 100] J/cm², a penetration depth not in
/// (0, 0.1] mm, an enamel thickness negative or non-finite), naming the field.
[[nodiscard]] Result<void> validate(const MaterialModel& material);

/// What one pulse, one track and one hatch pass remove in one tissue.
struct TrackProfile {
    double beam_radius_mm = 0.0;      ///< w at the surface (1/e² radius)
    double log_fluence_ratio = 0.0;   ///< L = ln(F0 / F_th) at the surface; <= 0: no ablation
    double radius_mm = 0.0;           ///< R = w sqrt(L/2): half-width of the groove (0 if L <= 0)
    double coefficient_per_mm = 0.0;  ///< 2δ / (s w²), the track integral's factor
    double crater_depth_mm = 0.0;     ///< δ L, one pulse at its centre
    double pulse_volume_mm3 = 0.0;    ///< π δ w² L² / 4
    double pass_depth_mm = 0.0;       ///< pulse volume / (pulse spacing × line spacing)
    double efficiency_mm3_per_j = 0.0;
};

/// The profile of `tissue` for `laser` with the surface `defocus_mm` away from the focus (the
/// beam radius grows as w0·sqrt(1 + (z/z_R)²) and the peak fluence falls as (w0/w)²).
/// \pre validate(laser) passed.
TrackProfile track_profile(const LaserParameters& laser, const TissueAblation& tissue,
                           double defocus_mm = 0.0);

/// Depth (mm, along the beam) a single pass of a straight track removes at a point `along_mm`
/// from the track's start (in the direction of travel) and `across_mm` from its centre line,
/// for a track of `length_mm` (pulses from 0 to length). Exact for the continuous line of
/// paraboloid craters; 0 outside the groove.
inline double track_depth_mm(const TrackProfile& profile, double along_mm, double across_mm,
                             double length_mm) {
    const double a2 = profile.radius_mm * profile.radius_mm - across_mm * across_mm;
    if (!(a2 > 0)) return 0.0;
    const double a = std::sqrt(a2);
    const double u1 = std::max(along_mm - length_mm, -a);
    const double u2 = std::min(along_mm, a);
    if (!(u2 > u1)) return 0.0;
    return profile.coefficient_per_mm * (a2 * (u2 - u1) - (u2 * u2 * u2 - u1 * u1 * u1) / 3.0);
}

}  // namespace crownprep::geo
