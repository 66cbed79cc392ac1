#include "app/gui/app_state.h"

namespace crownprep::gui {

void Log::add(LogLevel level, std::string text) {
    double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    entries_.push_back({level, std::move(text), t});
    if (entries_.size() > 2000) {  // bounded; the oldest go first
        entries_.erase(entries_.begin(), entries_.begin() + 500);
        dismissed_ = dismissed_ > 500 ? dismissed_ - 500 : 0;
    }
}

const LogEntry* Log::latest_problem() const {
    for (std::size_t i = entries_.size(); i > dismissed_; --i)
        if (entries_[i - 1].level != LogLevel::Info) return &entries_[i - 1];
    return nullptr;
}

geo::BoundingBox ViewObject::world_bounds() const {
    geo::BoundingBox out;
    if (bounds.empty()) return out;
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? bounds.max.x() : bounds.min.x(), (c & 2) ? bounds.max.y() : bounds.min.y(),
                                     (c & 4) ? bounds.max.z() : bounds.min.z());
        out.extend(to_world * corner);
    }
    return out;
}

geo::BoundingBox AppState::scene_bounds() const {
    geo::BoundingBox all, visible;
    for (const auto& o : objects) {
        all.extend(o.world_bounds());
        if (o.visible) visible.extend(o.world_bounds());
    }
    return visible.empty() ? all : visible;
}

render::ClipPlane AppState::clip_plane() const {
    render::ClipPlane plane;
    plane.enabled = clip.enabled;
    geo::BoundingBox b = scene_bounds();
    if (b.empty()) {
        plane.enabled = false;
        return plane;
    }
    const int a = std::clamp(clip.axis, 0, 2);
    const double lo = b.min[a], hi = b.max[a];
    const double at = lo + static_cast<double>(std::clamp(clip.position, 0.0f, 1.0f)) * (hi - lo);
    // Remove the half facing the camera, so the cut face is what one sees; "flip" keeps that half.
    float sign = camera.eye()[a] >= static_cast<float>(at) ? -1.0f : 1.0f;
    if (clip.flip) sign = -sign;
    glm::vec3 n(0.0f);
    n[a] = -sign;
    plane.normal = n;
    plane.offset = static_cast<float>(-sign * at);
    return plane;
}

std::size_t AppState::total_triangles() const {
    std::size_t n = 0;
    for (const auto& o : objects) n += o.num_triangles;
    return n;
}

ViewObject* AppState::find(const std::string& name) {
    for (auto& o : objects)
        if (o.name == name) return &o;
    return nullptr;
}

const ViewObject* AppState::find(const std::string& name) const {
    for (const auto& o : objects)
        if (o.name == name) return &o;
    return nullptr;
}


}  // namespace crownprep::gui
