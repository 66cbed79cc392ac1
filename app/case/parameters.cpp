#include "app/case/parameters.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "app/case/assets.h"
#include "geometry/prep/preparation_params.h"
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
    {ParamId::AxisLayers, "axis_layers", "Geodesic layers", "", ParamKind::Integer, 4, 100, 20, 1,
     "%.0f layers", "--layers", StageId::Axis,
     "Intervals of the geodesic distance; the long axis is fitted through the centres of the "
     "occlusal 65 % of them (paper: stratified centre fitting, 10 layers, all fitted)."},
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
     0.1, 1.5, 0.5, 0.05, "%.2f mm", "--shoulder-radius", StageId::Preparation,
     "Radius of the rounded shoulder's inner (axio-gingival) angle; unused by the plain shoulder."},
    {ParamId::LineAngleRadiusMm, "line_angle_radius_mm", "Line-angle rounding", "mm",
     ParamKind::Real, 0.0, 1.5, 0.0, 0.05, "%.2f mm", "--line-angle-radius", StageId::Preparation,
     "Rounding of the internal axio-occlusal line angle: sharp angles concentrate stress in "
     "ceramic crowns."},
    {ParamId::MarginHeightMm, "margin_height_mm", "Margin height", "mm", ParamKind::Real, -1.0,
     2.0, 0.0, 0.05, "%+.2f mm", "--margin-height", StageId::Preparation,
     "Margin position relative to the gingival margin along the axis: + supragingival, - "
     "subgingival."},
    {ParamId::FissureSmoothingMm, "fissure_smoothing_mm", "Fissure smoothing", "mm",
     ParamKind::Real, 0.0, 1.0, 0.08, 0.01, "%.2f mm", "--fissure-smoothing",
     StageId::Preparation,
     "Smoothing of the reduced occlusal surface (Gaussian sigma): fissures and pits narrower than "
     "about twice it flatten out; 0 follows the original exactly at the reduction depth."},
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
    {ParamId::LaserEnamelMm, "laser_enamel_mm", "Enamel thickness", "mm", ParamKind::Real, 0.0,
     3.0, 1.5, 0.1, "%.1f mm", "--enamel-mm", StageId::LaserPath,
     "Enamel under the original's surface where the case has no enamel from the CBCT (a fixed "
     "shell; 0: all dentine). Enamel takes about twice the passes of dentine."},
    {ParamId::LaserFinishRounds, "laser_finish_rounds", "Finishing jobs", "", ParamKind::Integer,
     0, 8, 0, 1, "%.0f", "--finish-rounds", StageId::LaserPath,
     "Scan-and-finish rounds after the main job: the main job then keeps its dentine from running "
     "ahead where the enamel-dentine junction runs along the beam (it leaves enamel there), and "
     "each round plans what a scan of the result shows is left. 0: one job."},
    {ParamId::AblationVoxelMm, "ablation_voxel_mm", "Simulation voxel", "mm", ParamKind::Real,
     0.005, 0.1, 0.02, 0.005, "%.3f mm", "--voxel-mm", StageId::Ablation,
     "Resolution of the material-removal simulation (20 um holds the design's detail)."},
    {ParamId::RobotNoiseMm, "robot_noise_mm", "Robot noise", "mm", ParamKind::Real, 0.0, 0.5, 0.0,
     0.01, "%.2f mm", "--noise-mm", StageId::Ablation,
     "Standard deviation of the robot's focus and position error (published: 0.05-0.17 mm)."},
};
static_assert(std::size(kTable) == kParamCount, "one table row per ParamId");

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

std::optional<double> ParameterPreset::get(ParamId id) const {
    for (const auto& [k, v] : values)
        if (k == id) return v;
    return std::nullopt;
}

namespace {

const char* preset_title(geo::PreparationPreset k) {
    switch (k) {
        case geo::PreparationPreset::PaperStandardA: return "Paper standard A";
        case geo::PreparationPreset::PaperStandardB: return "Paper standard B";
        case geo::PreparationPreset::Zirconia: return "Monolithic zirconia";
        case geo::PreparationPreset::LithiumDisilicate: return "Lithium disilicate";
        case geo::PreparationPreset::MetalCeramic: return "Metal-ceramic";
        case geo::PreparationPreset::FullMetal: return "Full metal (gold)";
    }
    return "";
}

const char* preset_source(geo::PreparationPreset k) {
    switch (k) {
        case geo::PreparationPreset::PaperStandardA:
        case geo::PreparationPreset::PaperStandardB:
            return "Liang & Yuan, Parametric design of full crown preparation (the study's standards)";
        case geo::PreparationPreset::Zirconia:
        case geo::PreparationPreset::LithiumDisilicate:
            return "manufacturers' clinical guides for monolithic ceramics (geometry/prep/preparation_params.cpp)";
        case geo::PreparationPreset::MetalCeramic:
        case geo::PreparationPreset::FullMetal:
            return "Shillingburg, Fundamentals of Fixed Prosthodontics (geometry/prep/preparation_params.cpp)";
    }
    return "";
}

std::vector<ParameterPreset> parse_presets(std::string_view asset) {
    std::vector<ParameterPreset> out;
    const nlohmann::json j = nlohmann::json::parse(asset_text(asset), nullptr, false);
    if (!j.is_object() || !j.contains("presets") || !j["presets"].is_array()) return out;
    for (const auto& e : j["presets"]) {
        if (!e.is_object()) continue;
        ParameterPreset p;
        p.key = e.value("key", "");
        p.label = e.value("label", p.key);
        p.source = e.value("source", "");
        bool ok = !p.key.empty();
        for (auto it = e.begin(); it != e.end() && ok; ++it) {
            if (it.key() == "key" || it.key() == "label" || it.key() == "source") continue;
            const ParameterSpec* s = find_parameter(it.key());
            if (!s) {
                ok = false;
                break;
            }
            ParameterValues probe;
            auto set = it.value().is_string() ? probe.set(s->id, it.value().get<std::string>())
                       : it.value().is_number() ? probe.set(s->id, it.value().get<double>())
                                                : geo::Result<void>(geo::make_error(geo::ErrorCode::InvalidInput, ""));
            if (!set) ok = false;
            else p.values.emplace_back(s->id, probe.get(s->id));
        }
        if (ok) out.push_back(std::move(p));
    }
    return out;
}

/// The design presets are the designer's own (geometry/prep/preparation_params.cpp, where each
/// value's source is documented): one list, so the CLI, the window and the study agree.
std::vector<ParameterPreset> design_presets() {
    std::vector<ParameterPreset> out;
    for (geo::PreparationPreset k : geo::all_preparation_presets()) {
        const geo::PreparationParams g = geo::preparation_preset(k);
        ParameterPreset p;
        p.key = geo::to_string(k);
        char label[160];
        std::snprintf(label, sizeof label, "%s (%.2g / %.2g / %.0f deg, %s)", preset_title(k),
                      g.occlusal_reduction_mm, g.shoulder_width_mm, g.convergence_rad * 180.0 / M_PI,
                      geo::to_string(g.margin_type));
        p.label = label;
        p.source = preset_source(k);
        p.values = {{ParamId::OcclusalReductionMm, g.occlusal_reduction_mm},
                    {ParamId::ShoulderWidthMm, g.shoulder_width_mm},
                    {ParamId::ConvergenceDeg, g.convergence_rad * 180.0 / M_PI},
                    {ParamId::MarginType, static_cast<double>(margin_type_from_geo(g.margin_type))},
                    {ParamId::ShoulderRadiusMm, g.shoulder_radius_mm},
                    {ParamId::LineAngleRadiusMm, g.line_angle_radius_mm}};
        out.push_back(std::move(p));
    }
    return out;
}

}  // namespace

MarginType margin_type_from_geo(geo::MarginType t) {
    switch (t) {
        case geo::MarginType::Shoulder: return MarginType::Shoulder;
        case geo::MarginType::Chamfer: return MarginType::Chamfer;
        case geo::MarginType::RoundedShoulder: return MarginType::RoundedShoulder;
    }
    return MarginType::Shoulder;
}

geo::MarginType to_geo(MarginType t) {
    switch (t) {
        case MarginType::Shoulder: return geo::MarginType::Shoulder;
        case MarginType::Chamfer: return geo::MarginType::Chamfer;
        case MarginType::RoundedShoulder: return geo::MarginType::RoundedShoulder;
    }
    return geo::MarginType::Shoulder;
}

geo::PreparationParams preparation_params(const ParameterValues& v) {
    geo::PreparationParams p;
    p.occlusal_reduction_mm = v.get(ParamId::OcclusalReductionMm);
    p.shoulder_width_mm = v.get(ParamId::ShoulderWidthMm);
    p.convergence_rad = v.get(ParamId::ConvergenceDeg) * M_PI / 180.0;
    p.margin_type = to_geo(v.margin_type());
    p.shoulder_radius_mm = v.get(ParamId::ShoulderRadiusMm);
    p.line_angle_radius_mm = v.get(ParamId::LineAngleRadiusMm);
    p.margin_height_mm = v.get(ParamId::MarginHeightMm);
    p.fissure_smoothing_mm = v.get(ParamId::FissureSmoothingMm);
    return p;
}

const std::vector<ParameterPreset>& presets(PresetKind kind) {
    static const std::vector<ParameterPreset> design = design_presets();
    static const std::vector<ParameterPreset> laser = parse_presets("presets/laser.json");
    return kind == PresetKind::Design ? design : laser;
}

const ParameterPreset* find_preset(PresetKind kind, std::string_view key) {
    for (const auto& p : presets(kind))
        if (p.key == key) return &p;
    return nullptr;
}

geo::Result<void> apply_preset(const ParameterPreset& preset, ParameterValues& values) {
    ParameterValues next = values;
    for (const auto& [id, v] : preset.values)
        if (auto ok = next.set(id, v); !ok) return ok;
    values = next;
    return {};
}

}  // namespace crownprep::app
