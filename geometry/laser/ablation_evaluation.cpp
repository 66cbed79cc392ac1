#include "geometry/laser/ablation_evaluation.h"

#include <cmath>

namespace crownprep::geo {

double lattice_noise_mm(double pitch_mm) {
    return pitch_mm / std::sqrt(12.0);
}

Result<Evaluation> evaluate_ablation_result(const MeshArrays& before, const TriMesh& after,
                                            double mesh_voxel_mm, EvaluateOptions options,
                                            const Progress& progress) {
    if (before.triangles.empty())
        return Error{ErrorCode::InvalidInput,
                     "ablation result: no tooth before the first pass to measure it against"};
    Report quiet;  // the lattice surface's own build notes are not the user's
    auto original = build_trimesh(before, &quiet);
    if (!original) return original.error();
    options.profile.noise_sigma_mm = lattice_noise_mm(mesh_voxel_mm);
    return evaluate_preparation(*original, after, options, nullptr, progress);
}

}  // namespace crownprep::geo
