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
        if (!o.visible || !o.bvh || o.material.opacity <= 0.0f) continue;
        // Walk through hits that lie in the clipped-away half-space (a handful at most).
        double t_start = 0.0;
        for (int step = 0; step < 64; ++step) {
            const Eigen::Vector3d from = origin + t_start * dir;
            auto hit = o.bvh->intersect(from, dir);
            if (!hit) break;
            const double t = t_start + hit->t;
            if (best && t >= best->distance_mm) break;
            if (kept(hit->point)) {
                Pick p;
                p.point = {hit->point.x(), hit->point.y(), hit->point.z()};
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
