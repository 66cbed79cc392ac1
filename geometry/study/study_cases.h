#pragma once
// Ready-made study cases: the built-in sample morphologies (geometry/sample/molar.h) and real
// crowns read from files (e.g. ../shared/data/sjtu_teethrecon/per_tooth), so that `crownprep study`
// only adds its designer. Each case's StudyCaseData carries what a designer needs in
// `designer_input` (see the structs below).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "geometry/axis/long_axis.h"
#include "geometry/core/result.h"
#include "geometry/sample/molar.h"
#include "geometry/study/study.h"

namespace crownprep::geo {

/// designer_input of a sample case: the whole generated anatomy (tooth, pulp, gingival margin,
/// axis, landmarks), shared and immutable.
using SampleCaseInput = std::shared_ptr<const MolarAnatomy>;

/// `count` sample molars, seeds first_seed, first_seed + 1, …; case names "sample-<seed>". Each
/// load generates the tooth (~1.5 s); data: original = the tooth, pulp, axis = the sample's axis.
std::vector<StudyCase> sample_molar_cases(int count, std::uint64_t first_seed = 1);

/// designer_input of a real-crown case.
struct RealCrownInput {
    /// Closed margin loop on the crown, `margin_height_mm` above its cervical end along the axis,
    /// resampled every ~0.15 mm (the cut of the crown by the plane ⊥ axis there).
    std::vector<Eigen::Vector3d> margin;
    Axis axis;  ///< through the margin loop's centroid, along the crown's occlusal direction
};

struct RealCrownOptions {
    /// The crowns' occlusal direction (the sjtu data: +y). The axis is this direction through the
    /// margin's centroid: the crown alone cannot tell its long axis better.
    Eigen::Vector3d occlusal = Eigen::Vector3d::UnitY();
    double margin_height_mm = 1.5;
    double margin_spacing_mm = 0.15;
};

/// One case per mesh file (closed crowns), named after the file's stem, in the given order.
/// Errors at load (recorded per case by run_study): the file's read errors, InvalidInput (an open
/// crown, no closed cut at the margin height).
std::vector<StudyCase> real_crown_cases(const std::vector<std::filesystem::path>& files,
                                        const RealCrownOptions& options = {});

/// The lower premolar and molar crowns in `dir` (sjtu naming "…FDI=34.obj" … "FDI=47.obj": FDI
/// 34–37 and 44–47), sorted by name. Errors: Io (not a folder), NotFound (no such file in it).
[[nodiscard]] Result<std::vector<std::filesystem::path>> premolar_and_molar_crowns(
    const std::filesystem::path& dir);

/// The margin loop and axis of a real crown (what real_crown_cases puts in designer_input).
/// Errors: InvalidInput (empty or open mesh, zero occlusal direction, no closed cut there).
[[nodiscard]] Result<RealCrownInput> real_crown_margin(const TriMesh& crown,
                                                       const RealCrownOptions& options = {});

}  // namespace crownprep::geo
