#include "geometry/mesh_ops/decimate.h"

#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <cmath>
#include <string>

namespace crownprep::geo {

Result<DecimateResult> decimate(TriMesh& mesh, const DecimateOptions& options, const Progress& progress) {
    DecimateResult result;
    result.faces_before = mesh.n_faces();
    for (auto f : mesh.faces())
        if (mesh.status(f).deleted()) --result.faces_before;
    if (result.faces_before == 0) return Error{ErrorCode::InvalidInput, "decimate: the mesh has no faces"};
    if (options.target_faces == 0)
        return Error{ErrorCode::InvalidInput, "decimate: target face count is 0 (give at least 4)"};
    if (options.target_faces >= result.faces_before) {
        result.faces_after = result.faces_before;
        result.reached_target = true;
        return result;
    }
    if (progress.cancelled()) return Error{ErrorCode::Cancelled, "decimation cancelled"};
    progress.report(0.0, "decimate");

    using Decimater = OpenMesh::Decimater::DecimaterT<TriMesh>;
    using Quadric = OpenMesh::Decimater::ModQuadricT<TriMesh>::Handle;
    using NormalFlip = OpenMesh::Decimater::ModNormalFlippingT<TriMesh>::Handle;
    Decimater dec(mesh);
    Quadric quadric;
    NormalFlip flip;
    dec.add(quadric);
    dec.add(flip);
    // The quadric module ranks collapses; it only rejects them when a maximum error is set.
    if (options.max_error_mm > 0) dec.module(quadric).set_max_err(options.max_error_mm * options.max_error_mm, false);
    else dec.module(quadric).unset_max_err();
    dec.module(flip).set_max_normal_deviation(options.max_normal_flip_rad * 180.0 / M_PI);
    if (!dec.initialize()) return Error{ErrorCode::Internal, "decimate: OpenMesh decimater did not initialise"};
    dec.decimate_to_faces(0, options.target_faces);
    mesh.garbage_collection();
    mesh.update_normals();
    result.faces_after = mesh.n_faces();
    result.reached_target = result.faces_after <= options.target_faces;
    progress.report(1.0, "decimate");
    return result;
}

}  // namespace crownprep::geo
