#pragma once
// RenderScene: a plain snapshot of what to draw this frame. The app fills it from its state; the
// renderer only reads it (and uploads dirty meshes), so drawing holds no application logic.

#include <glm/glm.hpp>

#include <array>
#include <optional>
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

/// How a mesh's per-vertex scalar (MeshRenderable::set_field) colours it.
enum class FieldStyle {
    None,       ///< plain material colour
    Deviation,  ///< signed distance, mm: blue (inside) .. green (within tolerance) .. red (outside)
    Bands,      ///< 0..1 normalised field in `bands` alternating layers (geodesic layers)
    /// Thickness, mm: red below tolerance_mm (too thin), yellow .. green .. blue up to range_mm
    Thickness,
};

struct FieldColoring {
    FieldStyle style = FieldStyle::None;
    float range_mm = 0.2f;      ///< Deviation: |value| that saturates blue / red
    float tolerance_mm = 0.02f; ///< Deviation: |value| below this is green
    int bands = 10;             ///< Bands: number of layers
};

/// Values at or above this mark "no data" (e.g. no correspondence): drawn in the material colour.
inline constexpr float kFieldNoData = 1e29f;

struct DrawObject {
    MeshRenderable* mesh = nullptr;  ///< not owned; uploaded on first draw after a change
    Material material;
    bool visible = true;
    glm::mat4 model{1.0f};           ///< object → world (the CT tooth after registration)
    FieldColoring field;
};

/// A textured rectangle in the scene (a CBCT slice): corners in mm, counter-clockwise from the
/// one at texture (0, 0), i.e. c0 (0,0), c1 (1,0), c2 (1,1), c3 (0,1).
struct ImagePlane {
    std::array<glm::vec3, 4> corners{};
    unsigned texture = 0;   ///< GL texture name (RGBA8), not owned
    float opacity = 0.9f;
    glm::vec4 frame_color{0.3f, 0.8f, 0.8f, 1.0f};  ///< outline, sRGB + alpha
};

struct Marker {
    glm::vec3 position{0.0f};  ///< mm
    float radius = 0.15f;      ///< mm
    glm::vec3 color = kMarkerBlue;
    bool show_hidden = false;  ///< also drawn faintly where a surface hides it (margin picks)
};

struct Polyline {
    std::vector<glm::vec3> points;  ///< mm
    glm::vec4 color{1.0f, 0.8f, 0.2f, 1.0f};  ///< sRGB + alpha
    bool closed = false;
    bool segments = false;  ///< pairs of points are separate segments (slice contours)
    bool show_hidden = false;  ///< also drawn faintly where a surface hides it (a margin under the bulge)
    float width_px = 2.0f;  ///< honoured where the driver supports wide lines
};

/// Keeps the half-space dot(normal, p) <= offset; the cut face is drawn solid in cap_color.
struct ClipPlane {
    bool enabled = false;
    glm::vec3 normal{0.0f, -1.0f, 0.0f};  ///< unit
    float offset = 0.0f;                  ///< mm
    glm::vec3 cap_color{0.80f, 0.70f, 0.62f};
};

/// Transfer functions for volume rendering (HU → colour and opacity).
enum class VolumePreset {
    Teeth,  ///< dentin ivory, enamel white; bone and soft tissue clear
    Bone,   ///< bone and teeth, soft tissue clear
};

/// A CT volume ray-marched inside its box (drawn over the opaque scene, blended).
struct VolumeView {
    unsigned texture = 0;           ///< GL 3-D texture (R16: (HU + 32768) / 65535), not owned
    glm::mat4 texture_to_world{1};  ///< texture coordinates [0,1]^3 → world mm
    glm::ivec3 dims{1};             ///< voxels (for the step size and gradients)
    VolumePreset preset = VolumePreset::Teeth;
    float opacity = 1.0f;           ///< overall opacity scale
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
    std::vector<ImagePlane> planes;
    std::optional<VolumeView> volume;
    ClipPlane clip;
    Background background;
    float rim = 0.35f;
    float exposure = 0.80f;
};

}  // namespace crownprep::render
