#pragma once
// The workflow's long steps as LoadJob work (worker thread) and the quick ones the GUI thread
// runs directly. Each job returns its meshes ready to draw plus an `apply` step that stores the
// non-mesh results (transforms, loops, axes) in AppState on the GUI thread.

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "app/gui/load_job.h"
#include "geometry/core/mesh.h"
#include "geometry/spatial/bvh.h"
#include "geometry/volume/volume.h"

namespace crownprep::gui {

/// A mesh prepared for display (BVH + GPU arrays) under `name`.
LoadedObject make_loaded_object(std::string name, geo::TriMesh mesh, const glm::vec3& color,
                                bool soft_tissue);

/// Segments the tooth under `seed` (CT patient mm) at `iso_hu` → object "CT tooth" (CT frame).
LoadWork segmentation_work(std::shared_ptr<const geo::Volume> volume, Eigen::Vector3d seed,
                           double iso_hu);

/// Landmark alignment of the picked pairs, then trimmed point-to-plane ICP of the CT tooth onto
/// `fixed` (the scan crown when it is cut, else the whole scan), with every iterate recorded.
LoadWork registration_work(std::shared_ptr<const geo::TriMesh> ct_tooth,
                           std::shared_ptr<const geo::TriMesh> fixed, bool fixed_is_crown,
                           std::vector<Eigen::Vector3d> ct_points,
                           std::vector<Eigen::Vector3d> scan_points);

/// Laplacian fusion of the registered CT tooth with the scan crown → object "fused tooth" (scan
/// frame).
LoadWork fusion_work(std::shared_ptr<const geo::TriMesh> ct_tooth, Eigen::Isometry3d ct_to_scan,
                     std::shared_ptr<const geo::TriMesh> scan_crown);

/// Builds the margin tracer (curvature, adjacency) for `object` off the GUI thread.
LoadWork margin_tracer_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object);

/// Cuts `object` along the closed `loop` → "scan crown" + "gingiva" (a scan) or
/// "clinical crown" + "root" (a tooth).
LoadWork cut_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object,
                  std::vector<Eigen::Vector3d> loop);

/// Geodesic field from `origin`, its layers' centres and the fitted long axis on `object`.
LoadWork axis_work(std::shared_ptr<const geo::TriMesh> mesh, std::string object,
                   Eigen::Vector3d origin, int layers);

/// Signed distance (mm) from each vertex of `mesh` (placed by `to_world`) to the surface in
/// `target` (scene frame), positive outside; kFieldNoData where the nearest point is farther
/// than `max_mm` (the roots, which the scan does not cover).
std::vector<float> signed_deviation(const geo::TriMesh& mesh, const Eigen::Isometry3d& to_world,
                                    const geo::TriMesh& target, const geo::TriangleBvh& target_bvh,
                                    double max_mm);

}  // namespace crownprep::gui
