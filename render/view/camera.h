#pragma once
// Camera: an orbit camera around a target point (GL-free). Named views use the tooth frame of the
// sample (+z occlusal, +x mesial, +y lingual). Pixel coordinates have their origin at the top-left
// corner of the viewport, y down; pixel (i, j) covers [i, i+1) × [j, j+1), its centre is i + 0.5.

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <optional>
#include <string_view>

namespace crownprep::render {

enum class NamedView { Iso, Occlusal, Buccal, Lingual, Mesial, Distal };

/// Parses "iso", "occlusal", ... (case-sensitive); nullopt for anything else.
std::optional<NamedView> parse_named_view(std::string_view name);
const char* to_string(NamedView v);

/// A ray in world space (mm), in double precision for exact picking.
struct Ray {
    glm::dvec3 origin;
    glm::dvec3 direction;  ///< unit
};

class Camera {
public:
    /// The tooth frame the named views and the orbit's yaw follow: `occlusal` up, `mesial` to
    /// the right of the buccal view (made perpendicular). Default: the sample's +z occlusal, +x
    /// mesial. A real scan in another frame sets its occlusal direction here.
    void set_frame(const glm::vec3& occlusal, const glm::vec3& mesial);
    glm::vec3 frame_up() const { return frame_z_; }
    /// Rotates about the target: `yaw` about the frame's occlusal axis, `pitch` about the
    /// camera's right axis; radians.
    void orbit(float yaw_rad, float pitch_rad);
    /// Moves target and eye in the view plane so that the point under the cursor follows it;
    /// `dx_px`, `dy_px` in pixels of a viewport `viewport_height_px` tall.
    void pan(float dx_px, float dy_px, float viewport_height_px);
    /// Multiplies the distance to the target by `factor` (< 1 zooms in), clamped to sane bounds.
    void zoom(float factor);

    /// Frames a sphere (centre, radius in mm) so it fills the view with a small margin; also sets
    /// the scene radius used for near/far planes.
    void fit(const glm::vec3& center, float radius);
    /// Moves the target to `point`, keeping orientation and distance.
    void focus(const glm::vec3& point) { target_ = point; }
    /// Looks at the target from a named side; keeps target and distance.
    void set_view(NamedView v);
    /// Sets the orientation from the direction target→eye and the screen-up vector (world).
    void look_from(const glm::vec3& eye_direction, const glm::vec3& up);

    glm::mat4 view_matrix() const;
    glm::mat4 projection_matrix(float aspect) const;
    glm::vec3 eye() const;
    glm::vec3 forward() const;  ///< unit, from the eye towards the target
    glm::vec3 right() const;
    glm::vec3 up() const;

    /// The ray through window position `pixel` (continuous, top-left origin) of a viewport of
    /// `viewport` pixels.
    Ray pick_ray(const glm::dvec2& pixel, const glm::ivec2& viewport) const;
    /// Inverse of pick_ray: the window position of a world point (continuous pixels).
    glm::dvec2 project(const glm::dvec3& world, const glm::ivec2& viewport) const;

    const glm::vec3& target() const { return target_; }
    void set_target(const glm::vec3& t) { target_ = t; }
    /// Camera-to-world rotation (the camera looks down its -z).
    const glm::quat& orientation() const { return orientation_; }
    void set_orientation(const glm::quat& q) { orientation_ = glm::normalize(q); }
    float distance() const { return distance_; }
    float fov_y() const { return fov_y_; }
    float scene_radius() const { return scene_radius_; }
    void set_distance(float d) { distance_ = d; }
    void set_scene_radius(float r) { scene_radius_ = r; }

private:
    glm::vec3 target_{0.0f};
    float distance_ = 30.0f;
    float fov_y_ = glm::radians(30.0f);
    float scene_radius_ = 10.0f;
    glm::quat orientation_{1.0f, 0.0f, 0.0f, 0.0f};  ///< camera-to-world rotation (camera looks down -z)
    glm::vec3 frame_x_{1, 0, 0}, frame_y_{0, 1, 0}, frame_z_{0, 0, 1};  ///< mesial, lingual, occlusal
};

}  // namespace crownprep::render
