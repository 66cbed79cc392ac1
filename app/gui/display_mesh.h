#pragma once
// What the window needs to show and pick a mesh: its BVH and its GPU arrays, prepared off the UI
// thread (by the job that made the mesh) and shared by every view of the same mesh.

#include <map>
#include <memory>

#include "geometry/core/mesh.h"
#include "geometry/spatial/bvh.h"
#include "render/mesh_renderable.h"

namespace crownprep::gui {

struct DisplayMesh {
    std::shared_ptr<const geo::TriangleBvh> bvh;
    std::shared_ptr<const render::MeshGpuData> gpu;
    geo::BoundingBox bounds;  ///< the mesh's own frame
};

/// Builds the BVH and GPU arrays (any thread; ~100 ms for 200k triangles).
std::shared_ptr<const DisplayMesh> make_display_mesh(const geo::TriMesh& mesh);

/// Display data by mesh: made once per mesh, reused while the mesh lives (after undo, a redo, a
/// tool switching back). Entries whose mesh is gone are dropped on prune().
class DisplayCache {
  public:
    /// The cached display data of `mesh`, or made now (UI thread).
    std::shared_ptr<const DisplayMesh> get(const std::shared_ptr<const geo::TriMesh>& mesh);
    /// Adds display data made elsewhere (a job).
    void put(const std::shared_ptr<const geo::TriMesh>& mesh, std::shared_ptr<const DisplayMesh> d);
    void prune();

  private:
    struct Entry {
        std::weak_ptr<const geo::TriMesh> mesh;
        std::shared_ptr<const DisplayMesh> display;
    };
    std::map<const geo::TriMesh*, Entry> entries_;
};

}  // namespace crownprep::gui
