// TEMPORARY: stages 9-12 while their geometry is being built on helper branches.

#include "app/case/stages/stage_common.h"

namespace crownprep::app {

namespace {

using namespace stages;

template <StageId S>
const StageDef& pending() {
    static const StageDef def{
        S,
        [](const Case&) { return StageDeps{}; },
        false,
        false,
        [](const Plan&) -> geo::Result<StageRun> {
            return geo::make_error(geo::ErrorCode::Unsupported,
                                   std::string(stage_title(S)) + ": not available in this build");
        },
        [](const Plan&) -> json { return nullptr; },
        [](const Plan&, const fs::path&, std::vector<std::string>&) -> geo::Result<void> { return {}; },
        [](const Plan&, const fs::path&) -> geo::Result<StageValue> {
            return geo::make_error(geo::ErrorCode::Unsupported, "not available");
        }};
    return def;
}

}  // namespace

const StageDef& preparation_stage() { return pending<StageId::Preparation>(); }
const StageDef& evaluation_stage() { return pending<StageId::Evaluation>(); }
const StageDef& laser_path_stage() { return pending<StageId::LaserPath>(); }
const StageDef& ablation_stage() { return pending<StageId::Ablation>(); }

}  // namespace crownprep::app
