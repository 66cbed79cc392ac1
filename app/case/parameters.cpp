#include "app/case/parameters.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "app/case/stage_id.h"

namespace crownprep::app {

namespace {

constexpr const char* kMarginTypeNames[] = {"shoulder", "chamfer", "rounded_shoulder"};

// The table. Ranges: the issues' design ranges (occlusal 0.5-3 mm, shoulder 0.3-1.5 mm, total
// convergence 2-20 deg), the published laser (DESIGN.md reference figures) and what the
// algorithms tolerate. Defaults: the paper's first standard and the published system.
const ParameterSpec kTable[] = {
    {ParamId::IsoHu, "iso_hu", "Tooth threshold", "HU", ParamKind::Real, 200, 3000, 1000, 10,
     "%.0f HU", "--iso", StageId::CtTooth,
     "Iso-value of the CT tooth surface: dentine/enamel above, ligament and pulp below; 1000 HU "
     "sits near the partial-volume midpoint of dentine and ligament."},
    {ParamId::EnamelHu, "enamel_hu", "Enamel threshold", "HU", ParamKind::Real, 500, 4000, 2000,
     10, "%.0f HU", "--enamel", StageId::CtTooth,
     "Only enamel reaches it: without a seed pick, the tooth is seeded in the largest enamel "
     "component, not in the jaw bone."},
    {ParamId::CtSmoothIterations, "ct_smooth_iterations", "CT smoothing", "", ParamKind::Integer,
     0, 50, 0, 1, "%.0f iterations", "--smooth", StageId::CtTooth,
     "Taubin smoothing of the segmented tooth; 0 keeps the sub-voxel iso-surface as measured."},
    {ParamId::AxisLayers, "axis_layers", "Geodesic layers", "", ParamKind::Integer, 3, 100, 10, 1,
     "%.0f layers", "--layers", StageId::Axis,
     "Intervals of the geodesic distance whose centres the long axis is fitted through (paper: "
     "stratified centre fitting)."},
    {ParamId::OcclusalReductionMm, "occlusal_reduction_mm", "Occlusal reduction", "mm",
     ParamKind::Real, 0.5, 3.0, 2.0, 0.05, "%.2f mm", "--occlusal", StageId::Preparation,
     "Distance along the long axis between the original and the prepared occlusal surfaces."},
    {ParamId::ShoulderWidthMm, "shoulder_width_mm", "Shoulder width", "mm", ParamKind::Real, 0.3,
     1.5, 1.0, 0.05, "%.2f mm", "--shoulder", StageId::Preparation,
     "Width of the margin ledge, perpendicular to the long axis, from the margin inward."},
    {ParamId::ConvergenceDeg, "convergence_deg", "Convergence", "deg", ParamKind::Real, 2.0, 20.0,
     6.0, 0.25, "%.2f deg", "--convergence", StageId::Preparation,
     "Total occlusal convergence: the angle between opposite axial walls (each wall is tilted by "
     "half of it)."},
    {ParamId::MarginType, "margin_type", "Margin type", "", ParamKind::Choice, 0, 2, 0, 1, "%s",
     "--margin-type", StageId::Preparation,
     "Shoulder (flat ledge), chamfer (concave curve) or rounded shoulder (ledge with a rounded "
     "inner angle).",
     kMarginTypeNames},
    {ParamId::ShoulderRadiusMm, "shoulder_radius_mm", "Shoulder rounding", "mm", ParamKind::Real,
     0.0, 1.5, 0.3, 0.05, "%.2f mm", "--shoulder-radius", StageId::Preparation,
     "Radius of the rounded shoulder's inner (axio-gingival) angle; unused by the plain shoulder."},
    {ParamId::LineAngleRadiusMm, "line_angle_radius_mm", "Line-angle rounding", "mm",
     ParamKind::Real, 0.0, 1.5, 0.3, 0.05, "%.2f mm", "--line-angle-radius", StageId::Preparation,
     "Rounding of the internal axio-occlusal line angle: sharp angles concentrate stress in "
     "ceramic crowns."},
    {ParamId::MarginHeightMm, "margin_height_mm", "Margin height", "mm", ParamKind::Real, -2.0,
     2.0, 0.0, 0.05, "%+.2f mm", "--margin-height", StageId::Preparation,
     "Margin position relative to the gingival margin along the axis: + supragingival, - "
     "subgingival."},
    {ParamId::FissureSmoothingMm, "fissure_smoothing_mm", "Fissure smoothing", "mm",
     ParamKind::Real, 0.0, 2.0, 0.3, 0.05, "%.2f mm", "--fissure-smoothing",
     StageId::Preparation,
     "Width of the fissures and pits the prepared occlusal surface bridges; 0 follows the "
     "original exactly at the reduction depth."},
    {ParamId::LaserSpotUm, "laser_spot_um", "Spot diameter", "um", ParamKind::Real, 10, 200, 38,
     1, "%.0f um", "--spot-um", StageId::LaserPath,
     "Focal spot diameter of the ultra-short-pulse laser (published system: 38 um)."},
    {ParamId::LaserOverlap, "laser_overlap", "Overlap", "", ParamKind::Real, 0.0, 0.9, 0.5, 0.05,
     "%.2f", "--overlap", StageId::LaserPath,
     "Overlap of neighbouring spots and lines (0.5: the line spacing is half a spot)."},
    {ParamId::LaserSpeedMmS, "laser_speed_mm_s", "Scan speed", "mm/s", ParamKind::Real, 50, 5000,
     1900, 10, "%.0f mm/s", "--speed-mm-s", StageId::LaserPath,
     "Galvanometer marking speed (published system: 1900 mm/s)."},
    {ParamId::LaserRateKhz, "laser_rate_khz", "Pulse rate", "kHz", ParamKind::Real, 1, 2000, 100,
     1, "%.0f kHz", "--rate-khz", StageId::LaserPath,
     "Pulse repetition rate (published system: 100 kHz)."},
    {ParamId::LaserLayerMm, "laser_layer_mm", "Layer step", "mm", ParamKind::Real, 0.02, 0.5, 0.1,
     0.01, "%.2f mm", "--layer-mm", StageId::LaserPath,
     "Focal step between layers (published system: >= 0.1 mm)."},
    {ParamId::AblationVoxelMm, "ablation_voxel_mm", "Simulation voxel", "mm", ParamKind::Real,
     0.005, 0.1, 0.02, 0.005, "%.3f mm", "--voxel-mm", StageId::Ablation,
     "Resolution of the material-removal simulation (20 um holds the design's detail)."},
    {ParamId::RobotNoiseMm, "robot_noise_mm", "Robot noise", "mm", ParamKind::Real, 0.0, 0.5, 0.0,
     0.01, "%.2f mm", "--noise-mm", StageId::Ablation,
     "Standard deviation of the robot's focus and position error (published: 0.05-0.17 mm)."},
};
static_assert(std::size(kTable) == kParamCount, "one table row per ParamId");

// Textbook preparation values. The paper's two standards are the study's; the materials follow
// the manufacturers' preparation guidelines and Rosenstiel, Contemporary Fixed Prosthodontics
// (5th ed., ch. 9-11) / Shillingburg, Fundamentals of Fixed Prosthodontics (4th ed.).
const DesignPreset kPresets[] = {
    {"paper-1", "Paper standard 1 (2 / 1 / 6)", 2.0, 1.0, 6.0, MarginType::Shoulder, 0.0,
     "Liang & Yuan: occlusal 2 mm, shoulder 1 mm, convergence 6 deg"},
    {"paper-2", "Paper standard 2 (1 / 0.5 / 4)", 1.0, 0.5, 4.0, MarginType::Shoulder, 0.0,
     "Liang & Yuan: occlusal 1 mm, shoulder 0.5 mm, convergence 4 deg"},
    {"zirconia", "Monolithic zirconia", 1.0, 0.5, 8.0, MarginType::Chamfer, 0.5,
     "monolithic zirconia: 1.0-1.5 mm occlusal, 0.5 mm chamfer, 6-10 deg (manufacturer "
     "guidelines)"},
    {"lithium-disilicate", "Lithium disilicate", 1.5, 1.0, 8.0, MarginType::RoundedShoulder, 0.5,
     "lithium disilicate (IPS e.max CAD guide): 1.5 mm occlusal, 1.0 mm rounded shoulder, 6-10 "
     "deg"},
    {"metal-ceramic", "Metal-ceramic", 2.0, 1.2, 6.0, MarginType::Shoulder, 0.0,
     "metal-ceramic (Shillingburg): 1.5-2 mm occlusal, 1.0-1.5 mm facial shoulder, ~6 deg"},
    {"full-metal", "Full metal (gold)", 1.5, 0.5, 6.0, MarginType::Chamfer, 0.5,
     "cast gold (Shillingburg): 1.5 mm functional / 1.0 mm non-functional cusps, 0.5 mm chamfer, "
     "~6 deg"},
};

std::string number_text(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

}  // namespace

std::span<const ParameterSpec> parameter_table() { return kTable; }

const ParameterSpec& spec(ParamId id) { return kTable[static_cast<std::size_t>(id)]; }

const ParameterSpec* find_parameter(std::string_view key) {
    for (const auto& s : kTable)
        if (key == s.key) return &s;
    return nullptr;
}

const char* to_string(MarginType t) { return kMarginTypeNames[static_cast<int>(t)]; }

ParameterValues::ParameterValues() {
    for (const auto& s : kTable) values_[static_cast<std::size_t>(s.id)] = s.default_value;
}

geo::Result<void> check_value(const ParameterSpec& s, double value) {
    if (!std::isfinite(value) || value < s.min || value > s.max) {
        char buf[256];
        if (s.kind == ParamKind::Choice)
            std::snprintf(buf, sizeof buf, "%s: choice %g does not exist", s.key, value);
        else
            std::snprintf(buf, sizeof buf, "%s: value %g is out of range [%g, %g]%s%s", s.key,
                          value, s.min, s.max, *s.unit ? " " : "", s.unit);
        return geo::make_error(geo::ErrorCode::InvalidInput, buf);
    }
    if (s.kind != ParamKind::Real && value != std::floor(value))
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               std::string(s.key) + ": must be a whole number");
    return {};
}

geo::Result<void> ParameterValues::set(ParamId id, double value) {
    if (auto ok = check_value(spec(id), value); !ok) return ok;
    values_[static_cast<std::size_t>(id)] = value;
    return {};
}

geo::Result<void> ParameterValues::set(ParamId id, std::string_view text) {
    const ParameterSpec& s = spec(id);
    if (s.kind == ParamKind::Choice) {
        for (std::size_t i = 0; i < s.choices.size(); ++i)
            if (text == s.choices[i]) return set(id, static_cast<double>(i));
        std::string names;
        for (const char* c : s.choices) names += std::string(names.empty() ? "" : ", ") + c;
        return geo::make_error(geo::ErrorCode::InvalidInput, std::string(s.key) + ": '" +
                                                                 std::string(text) +
                                                                 "' is not one of " + names);
    }
    const std::string t(text);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               std::string(s.key) + ": '" + t + "' is not a number");
    return set(id, v);
}

std::string ParameterValues::text(ParamId id) const {
    const ParameterSpec& s = spec(id);
    if (s.kind == ParamKind::Choice) return s.choices[static_cast<std::size_t>(get_int(id))];
    return number_text(get(id));
}

std::span<const DesignPreset> design_presets() { return kPresets; }

const DesignPreset* find_design_preset(std::string_view key) {
    for (const auto& p : kPresets)
        if (key == p.key) return &p;
    return nullptr;
}

void apply_preset(const DesignPreset& p, ParameterValues& v) {
    (void)v.set(ParamId::OcclusalReductionMm, p.occlusal_reduction_mm);
    (void)v.set(ParamId::ShoulderWidthMm, p.shoulder_width_mm);
    (void)v.set(ParamId::ConvergenceDeg, p.convergence_deg);
    (void)v.set(ParamId::MarginType, static_cast<double>(p.margin_type));
    (void)v.set(ParamId::ShoulderRadiusMm, p.shoulder_radius_mm);
}

}  // namespace crownprep::app
