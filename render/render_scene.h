#pragma once
// RenderScene: a plain snapshot of what to draw this frame. The app fills it from its state; the
// renderer only reads it (and uploads dirty meshes), so drawing holds no application logic.

#include <glm/glm.hpp>

#include <vector>

#include "render/view/camera.h"

namespace crownprep::render {

class MeshRenderable;

/// Surface look presets (colours are sRGB in [0, 1]).
struct Material {
    glm::vec3 color{0.929f, 0.902f, 0.839f};  ///< enamel ivory #EDE6D6
    float opacity = 1.0f;
    float gloss = 0.55f;     ///< 0 matte .. 1 polished
    float specular = 0.45f;
};

inline constexpr glm::vec3 kEnamelIvory{0.929f, 0.902f, 0.839f};  ///< #EDE6D6
inline constexpr glm::vec3 kGumPink{0.847f, 0.549f, 0.549f};      ///< #D88C8C
/// A model scan is a scan of a stone cast: show it in die-stone beige, so teeth read as teeth.
inline constexpr glm::vec3 kModelStone{0.871f, 0.831f, 0.757f};   ///< #DED4C1
inline constexpr glm::vec3 kMarkerBlue{0.12f, 0.56f, 0.98f};

struct DrawObject {
    MeshRenderable* mesh = nullptr;  ///< not owned; uploaded on first draw after a change
    Material material;
    bool visible = true;
};

struct Marker {
    glm::vec3 position{0.0f};  ///< mm
    float radius = 0.15f;      ///< mm
    glm::vec3 color = kMarkerBlue;
};

struct Polyline {
    std::vector<glm::vec3> points;  ///< mm
    glm::vec4 color{1.0f, 0.8f, 0.2f, 1.0f};  ///< sRGB + alpha
    bool closed = false;
    float width_px = 2.0f;  ///< honoured where the driver supports wide lines
};

/// Keeps the half-space dot(normal, p) <= offset; the cut face is drawn solid in cap_color.
struct ClipPlane {
    bool enabled = false;
    glm::vec3 normal{0.0f, -1.0f, 0.0f};  ///< unit
    float offset = 0.0f;                  ///< mm
    glm::vec3 cap_color{0.80f, 0.70f, 0.62f};
};

struct Background {
    glm::vec3 top{0.275f, 0.325f, 0.388f};     ///< sRGB, slate blue-grey
    glm::vec3 bottom{0.090f, 0.106f, 0.129f};  ///< sRGB, near black
};

struct RenderScene {
    Camera camera;
    std::vector<DrawObject> objects;
    std::vector<Marker> markers;
    std::vector<Polyline> polylines;
    ClipPlane clip;
    Background background;
    float rim = 0.35f;
    float exposure = 0.80f;
};

}  // namespace crownprep::render
