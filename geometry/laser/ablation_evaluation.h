#pragma once
// The simulated result measured like any preparation: the evaluator's occlusal reduction,
// shoulder width and convergence of what the laser job leaves, one rule for the ablation stage,
// `crownprep ablate --design` and the tests.

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/result.h"
#include "geometry/evaluate/preparation_evaluator.h"

namespace crownprep::geo {

/// Positional noise (sd, mm) of a surface extracted on a lattice of this pitch: a smooth wall
/// becomes a staircase whose points lie uniformly within half a pitch of it, sd pitch / sqrt(12)
/// (a 3° taper steps one pitch sideways every 0.8 mm at 0.04 mm).
double lattice_noise_mm(double pitch_mm);

/// Measures the simulated result `after` like any preparation (evaluate_preparation). Its
/// "before" is the tooth on the simulator's own lattice (AblationResult::initial_surface, or
/// AblationSimulator::surface() before the first pass): against the original mesh the lattice's
/// half-voxel steps would read as cut root and blur the margin. The profile fits tolerate the
/// lattice's staircase (options.profile.noise_sigma_mm = lattice_noise_mm(mesh_voxel_mm)).
/// Errors: InvalidInput (an empty or broken mesh), as evaluate_preparation.
[[nodiscard]] Result<Evaluation> evaluate_ablation_result(const MeshArrays& before,
                                                          const TriMesh& after,
                                                          double mesh_voxel_mm,
                                                          EvaluateOptions options = {},
                                                          const Progress& progress = {});

}  // namespace crownprep::geo
