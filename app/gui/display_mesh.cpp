#include "app/gui/display_mesh.h"

namespace crownprep::gui {

std::shared_ptr<const DisplayMesh> make_display_mesh(const geo::TriMesh& mesh) {
    auto d = std::make_shared<DisplayMesh>();
    const geo::MeshArrays arrays = geo::to_arrays(mesh);
    d->bvh = std::make_shared<const geo::TriangleBvh>(arrays);
    d->gpu = std::make_shared<const render::MeshGpuData>(render::prepare_mesh_data(arrays));
    d->bounds = geo::bounding_box(mesh);
    return d;
}

std::shared_ptr<const DisplayMesh> DisplayCache::get(const std::shared_ptr<const geo::TriMesh>& mesh) {
    if (!mesh) return nullptr;
    auto it = entries_.find(mesh.get());
    if (it != entries_.end() && !it->second.mesh.expired() && it->second.mesh.lock() == mesh)
        return it->second.display;
    auto d = make_display_mesh(*mesh);
    entries_[mesh.get()] = Entry{mesh, d};
    return d;
}

void DisplayCache::put(const std::shared_ptr<const geo::TriMesh>& mesh,
                       std::shared_ptr<const DisplayMesh> d) {
    if (!d || !mesh) return;
    entries_[mesh.get()] = Entry{mesh, std::move(d)};
}

void DisplayCache::prune() {
    for (auto it = entries_.begin(); it != entries_.end();)
        it = it->second.mesh.expired() ? entries_.erase(it) : std::next(it);
}

}  // namespace crownprep::gui
