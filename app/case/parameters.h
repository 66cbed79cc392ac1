#pragma once
// The parameter table: every design and processing parameter of a case, once, with its key, unit,
// range, default, help and the stage that reads it. Case validation, the window's sliders and the
// CLI flags all read this table, so their ranges cannot disagree.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/prep/preparation_params.h"

namespace crownprep::app {

enum class StageId : std::uint8_t;

/// One per parameter; the order is the order of the table (and of the case file's keys).
enum class ParamId : std::uint8_t {
    IsoHu,
    EnamelHu,
    CtSmoothIterations,
    AxisLayers,
    OcclusalReductionMm,
    ShoulderWidthMm,
    ConvergenceDeg,
    MarginType,
    ShoulderRadiusMm,
    LineAngleRadiusMm,
    MarginHeightMm,
    FissureSmoothingMm,
    LaserSpotUm,
    LaserOverlap,
    LaserSpeedMmS,
    LaserRateKhz,
    LaserLayerMm,
    LaserEnamelMm,
    LaserFinishRounds,
    AblationVoxelMm,
    RobotNoiseMm,
    Count
};
inline constexpr std::size_t kParamCount = static_cast<std::size_t>(ParamId::Count);

enum class ParamKind : std::uint8_t {
    Real,     ///< a number in [min, max]
    Integer,  ///< a whole number in [min, max]
    Choice,   ///< one of `choices`, stored as its index, written as its name
};

struct ParameterSpec {
    ParamId id;
    const char* key;       ///< case-file key and `set KEY VALUE` name: "shoulder_width_mm"
    const char* label;     ///< slider label: "Shoulder width"
    const char* unit;      ///< "mm", "deg", "HU", "" (shown beside the value)
    ParamKind kind;
    double min, max, default_value;
    double step;           ///< slider/drag step
    const char* format;    ///< printf format of the value for sliders ("%.2f mm")
    const char* cli_flag;  ///< the per-stage command's flag ("--shoulder"), or nullptr
    StageId stage;         ///< the first stage that reads it (its output goes stale on a change)
    const char* help;      ///< one sentence: what it does and why the default
    std::span<const char* const> choices = {};  ///< Choice only, by index
};

/// The whole table, in ParamId order.
std::span<const ParameterSpec> parameter_table();
const ParameterSpec& spec(ParamId id);
/// The spec whose key is `key`, or nullptr.
const ParameterSpec* find_parameter(std::string_view key);

enum class MarginType : std::uint8_t { Shoulder, Chamfer, RoundedShoulder };
const char* to_string(MarginType t);

/// The values of every parameter, defaults unless set. Plain data: copy freely.
class ParameterValues {
  public:
    ParameterValues();
    double get(ParamId id) const { return values_[static_cast<std::size_t>(id)]; }
    int get_int(ParamId id) const { return static_cast<int>(get(id)); }
    MarginType margin_type() const { return static_cast<MarginType>(get_int(ParamId::MarginType)); }
    /// Sets a value after checking it against the table (integers and choices must be whole).
    /// Errors: InvalidInput naming the key, the value and the range.
    [[nodiscard]] geo::Result<void> set(ParamId id, double value);
    /// Sets from text: a number, or for a choice its name ("chamfer").
    [[nodiscard]] geo::Result<void> set(ParamId id, std::string_view text);
    /// The value as the case file writes it ("1.5", "chamfer").
    std::string text(ParamId id) const;
    bool operator==(const ParameterValues&) const = default;

  private:
    std::array<double, kParamCount> values_{};
};

/// Checks `value` against `s`'s range and kind. Errors: InvalidInput "KEY: value V is out of
/// range [min, max] UNIT" (or "must be a whole number").
[[nodiscard]] geo::Result<void> check_value(const ParameterSpec& s, double value);

/// A named set of parameter values (assets/presets/*.json, embedded): the paper's two standards
/// and the crown materials for the design, the published system for the laser.
struct ParameterPreset {
    std::string key;     ///< "paper-1", "zirconia", "published"
    std::string label;   ///< "Paper standard 1 (2 / 1 / 6)"
    std::string source;  ///< where the values come from
    std::vector<std::pair<ParamId, double>> values;
    /// The preset's value of `id`, or nullopt when it does not set it.
    std::optional<double> get(ParamId id) const;
};

/// The designer's margin type of ours, and back.
MarginType margin_type_from_geo(geo::MarginType t);
geo::MarginType to_geo(MarginType t);
/// The design parameters of a parameter set (degrees to radians).
geo::PreparationParams preparation_params(const ParameterValues& values);

enum class PresetKind { Design, Laser };
// Design presets come from the designer (geo::preparation_preset), laser presets from
// assets/presets/laser.json.
/// The presets of a kind, in file order. The assets are checked by the tests: a malformed one
/// is a build error in practice, but at run time it only leaves the list shorter.
const std::vector<ParameterPreset>& presets(PresetKind kind);
const ParameterPreset* find_preset(PresetKind kind, std::string_view key);
/// Writes a preset's values into `values` (each checked against the table).
/// Errors: InvalidInput (a value outside the table's range).
[[nodiscard]] geo::Result<void> apply_preset(const ParameterPreset& preset, ParameterValues& values);

}  // namespace crownprep::app
