#include "app/case/stage_id.h"

namespace crownprep::app {

namespace {
struct Names {
    const char* key;
    const char* title;
};
constexpr Names kNames[] = {
    {"scan", "Scan"},
    {"cbct", "CBCT"},
    {"ct_tooth", "CT tooth"},
    {"margin", "Margin"},
    {"scan_crown", "Scan crown"},
    {"registration", "Registration"},
    {"fusion", "Fused tooth"},
    {"axis", "Long axis"},
    {"clinical_crown", "Clinical crown"},
    {"preparation", "Preparation"},
    {"evaluation", "Evaluation"},
    {"laser_path", "Laser path"},
    {"ablation", "Ablation"},
};
static_assert(std::size(kNames) == kStageCount, "one name per stage");
}  // namespace

const char* stage_key(StageId s) { return kNames[index(s)].key; }
const char* stage_title(StageId s) { return kNames[index(s)].title; }

std::optional<StageId> find_stage(std::string_view key) {
    for (std::size_t i = 0; i < kStageCount; ++i)
        if (key == kNames[i].key) return static_cast<StageId>(i);
    return std::nullopt;
}

}  // namespace crownprep::app
