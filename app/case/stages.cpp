#include "app/case/stages.h"

namespace crownprep::app {

const StageDef& stage_def(StageId s) {
    switch (s) {
        case StageId::Scan: return scan_stage();
        case StageId::Cbct: return cbct_stage();
        case StageId::CtTooth: return ct_tooth_stage();
        case StageId::Margin: return margin_stage();
        case StageId::ScanCrown: return scan_crown_stage();
        case StageId::Registration: return registration_stage();
        case StageId::Fusion: return fusion_stage();
        case StageId::Axis: return axis_stage();
        case StageId::ClinicalCrown: return clinical_crown_stage();
        case StageId::Preparation: return preparation_stage();
        case StageId::Evaluation: return evaluation_stage();
        case StageId::LaserPath: return laser_path_stage();
        case StageId::Ablation: return ablation_stage();
        case StageId::Count: break;
    }
    return scan_stage();
}

}  // namespace crownprep::app
