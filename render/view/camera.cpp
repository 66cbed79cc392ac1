#include "render/view/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace crownprep::render {

std::optional<NamedView> parse_named_view(std::string_view name) {
    if (name == "iso") return NamedView::Iso;
    if (name == "occlusal") return NamedView::Occlusal;
    if (name == "buccal") return NamedView::Buccal;
    if (name == "lingual") return NamedView::Lingual;
    if (name == "mesial") return NamedView::Mesial;
    if (name == "distal") return NamedView::Distal;
    return std::nullopt;
}

const char* to_string(NamedView v) {
    switch (v) {
        case NamedView::Iso: return "iso";
        case NamedView::Occlusal: return "occlusal";
        case NamedView::Buccal: return "buccal";
        case NamedView::Lingual: return "lingual";
        case NamedView::Mesial: return "mesial";
        case NamedView::Distal: return "distal";
    }
    return "iso";
}

void Camera::set_frame(const glm::vec3& occlusal, const glm::vec3& mesial) {
    if (glm::length(occlusal) < 1e-6f) return;
    const glm::vec3 z = glm::normalize(occlusal);
    glm::vec3 x = mesial - glm::dot(mesial, z) * z;
    if (glm::length(x) < 1e-4f) {
        // Any direction perpendicular to the occlusal one.
        x = std::abs(z.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
        x = x - glm::dot(x, z) * z;
    }
    frame_x_ = glm::normalize(x);
    frame_z_ = z;
    frame_y_ = glm::cross(frame_z_, frame_x_);
}

void Camera::orbit(float yaw_rad, float pitch_rad) {
    glm::quat yaw = glm::angleAxis(yaw_rad, frame_z_);
    glm::quat pitch = glm::angleAxis(pitch_rad, right());
    orientation_ = glm::normalize(yaw * pitch * orientation_);
}

void Camera::pan(float dx_px, float dy_px, float viewport_height_px) {
    if (viewport_height_px <= 0) return;
    float world_per_px = 2.0f * distance_ * std::tan(0.5f * fov_y_) / viewport_height_px;
    target_ += (-dx_px * right() + dy_px * up()) * world_per_px;
}

void Camera::zoom(float factor) {
    float r = std::max(scene_radius_, 1e-3f);
    distance_ = std::clamp(distance_ * factor, 0.02f * r, 50.0f * r);
}

void Camera::fit(const glm::vec3& center, float radius) {
    radius = std::max(radius, 1e-3f);
    target_ = center;
    scene_radius_ = radius;
    // The sphere touches the shorter (vertical) half-angle, with 15 % margin.
    distance_ = 1.15f * radius / std::sin(0.5f * fov_y_);
}

void Camera::look_from(const glm::vec3& eye_direction, const glm::vec3& up_hint) {
    glm::vec3 back = glm::normalize(eye_direction);  // camera +z
    glm::vec3 r = glm::cross(up_hint, back);
    if (glm::length(r) < 1e-6f) r = glm::cross(glm::vec3(0, 1, 0), back);
    r = glm::normalize(r);
    glm::vec3 u = glm::cross(back, r);
    glm::mat3 basis(r, u, back);
    orientation_ = glm::normalize(glm::quat_cast(basis));
}

void Camera::set_view(NamedView v) {
    const glm::vec3 x = frame_x_, y = frame_y_, z = frame_z_;
    switch (v) {
        case NamedView::Iso: look_from(0.55f * x - 1.0f * y + 0.85f * z, z); break;
        case NamedView::Occlusal: look_from(z, y); break;  // lingual at the top
        case NamedView::Buccal: look_from(-y, z); break;
        case NamedView::Lingual: look_from(y, z); break;
        case NamedView::Mesial: look_from(x, z); break;
        case NamedView::Distal: look_from(-x, z); break;
    }
}

glm::vec3 Camera::right() const { return orientation_ * glm::vec3(1, 0, 0); }
glm::vec3 Camera::up() const { return orientation_ * glm::vec3(0, 1, 0); }
glm::vec3 Camera::forward() const { return orientation_ * glm::vec3(0, 0, -1); }
glm::vec3 Camera::eye() const { return target_ - distance_ * forward(); }

glm::mat4 Camera::view_matrix() const { return glm::lookAt(eye(), target_, up()); }

glm::mat4 Camera::projection_matrix(float aspect) const {
    float r = std::max(scene_radius_, 1e-3f);
    float near_plane = std::max(distance_ - 3.0f * r, 0.01f * r);
    float far_plane = distance_ + 3.0f * r;
    return glm::perspective(fov_y_, std::max(aspect, 1e-3f), near_plane, far_plane);
}

Ray Camera::pick_ray(const glm::dvec2& pixel, const glm::ivec2& viewport) const {
    const double w = std::max(viewport.x, 1), h = std::max(viewport.y, 1);
    const double ndc_x = 2.0 * pixel.x / w - 1.0;
    const double ndc_y = 1.0 - 2.0 * pixel.y / h;
    const double tan_half = std::tan(0.5 * static_cast<double>(fov_y_));
    glm::dvec3 dir = glm::dvec3(forward()) + ndc_x * tan_half * (w / h) * glm::dvec3(right()) +
                     ndc_y * tan_half * glm::dvec3(up());
    return {glm::dvec3(eye()), glm::normalize(dir)};
}

glm::dvec2 Camera::project(const glm::dvec3& world, const glm::ivec2& viewport) const {
    const double w = std::max(viewport.x, 1), h = std::max(viewport.y, 1);
    const glm::dvec3 d = world - glm::dvec3(eye());
    const double depth = glm::dot(d, glm::dvec3(forward()));
    const double tan_half = std::tan(0.5 * static_cast<double>(fov_y_));
    const double ndc_x = glm::dot(d, glm::dvec3(right())) / (depth * tan_half * (w / h));
    const double ndc_y = glm::dot(d, glm::dvec3(up())) / (depth * tan_half);
    return {(ndc_x + 1.0) * 0.5 * w, (1.0 - ndc_y) * 0.5 * h};
}

}  // namespace crownprep::render
