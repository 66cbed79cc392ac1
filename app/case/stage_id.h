#pragma once
// The stages of a plan, in workflow order (DESIGN.md, "The workflow").

#include <cstdint>
#include <optional>
#include <string_view>

namespace crownprep::app {

enum class StageId : std::uint8_t {
    Scan,           ///< 1 the dental model scan, its occlusal direction
    Cbct,           ///< 2 the CBCT volume
    CtTooth,        ///< 3 the CT tooth (and pulp) segmented from the CBCT, or read from a file
    Margin,         ///< 4a the gingival margin traced through the margin picks on the scan
    ScanCrown,      ///< 4b the scan cut along the margin: scan crown + gingiva
    Registration,   ///< 5 CT -> scan rigid transform
    Fusion,         ///< 6 the fused tooth: scan-accurate crown on CT roots (scan frame)
    Axis,           ///< 7 the long axis of the fused tooth
    ClinicalCrown,  ///< 8 the fused tooth cut along the margin: clinical crown + root
    Preparation,    ///< 9 the prepared tooth
    Evaluation,     ///< 10 measurements of the preparation
    LaserPath,      ///< 11 the laser path and its time
    Ablation,       ///< 12 the simulated ablation
    Count
};
inline constexpr std::size_t kStageCount = static_cast<std::size_t>(StageId::Count);

inline constexpr std::size_t index(StageId s) { return static_cast<std::size_t>(s); }

/// Short machine name ("ct_tooth"): CLI `--until`, run.json and results keys.
const char* stage_key(StageId s);
/// What a user reads ("CT tooth").
const char* stage_title(StageId s);
std::optional<StageId> find_stage(std::string_view key);

}  // namespace crownprep::app
