#include "app/gui/picking.h"

namespace crownprep::gui {

std::optional<Pick> pick_surface(const AppState& state, const glm::dvec2& pixel, const glm::ivec2& viewport) {
    const render::Ray ray = state.camera.pick_ray(pixel, viewport);
    const Eigen::Vector3d origin(ray.origin.x, ray.origin.y, ray.origin.z);
    const Eigen::Vector3d dir(ray.direction.x, ray.direction.y, ray.direction.z);
    const render::ClipPlane clip = state.clip_plane();
    const Eigen::Vector3d n(clip.normal.x, clip.normal.y, clip.normal.z);
    auto kept = [&](const Eigen::Vector3d& p) { return !clip.enabled || n.dot(p) <= clip.offset; };

    std::optional<Pick> best;
    for (const auto& o : state.objects) {
        if (!o.visible || !o.bvh() || o.material.opacity <= 0.0f) continue;
        // Cast in the object's frame (rigid: distances are the same in both frames).
        const Eigen::Isometry3d to_local = o.to_world.inverse();
        const Eigen::Vector3d origin_local = to_local * origin;
        const Eigen::Vector3d dir_local = to_local.linear() * dir;
        // Walk through hits that lie in the clipped-away half-space (a handful at most).
        double t_start = 0.0;
        for (int step = 0; step < 64; ++step) {
            const Eigen::Vector3d from = origin_local + t_start * dir_local;
            auto hit = o.bvh()->intersect(from, dir_local);
            if (!hit) break;
            const double t = t_start + hit->t;
            if (best && t >= best->distance_mm) break;
            const Eigen::Vector3d world = o.to_world * hit->point;
            if (kept(world)) {
                Pick p;
                p.point = {world.x(), world.y(), world.z()};
                p.local = {hit->point.x(), hit->point.y(), hit->point.z()};
                p.object = o.name;
                p.triangle = hit->triangle;
                p.pixel = pixel;
                p.distance_mm = t;
                best = p;
                break;
            }
            t_start = t + 1e-7 * std::max(1.0, t);
        }
    }
    return best;
}

}  // namespace crownprep::gui
