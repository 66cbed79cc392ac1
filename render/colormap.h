#pragma once
// The deviation and thickness colour maps on the CPU, for legends: the same stops as deviation_color() in
// shaders/mesh.frag (keep the two in step).

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

namespace crownprep::render {

/// sRGB colour of a signed deviation `d` (mm): green within ±tolerance, yellow→red outside,
/// cyan→blue inside, saturating at ±range.
inline glm::vec3 deviation_color(float d, float range_mm, float tolerance_mm) {
    const float a = std::abs(d);
    if (a <= tolerance_mm) return {0.30f, 0.74f, 0.42f};
    const float t =
        std::clamp((a - tolerance_mm) / std::max(range_mm - tolerance_mm, 1e-6f), 0.0f, 1.0f);
    const glm::vec3 near_c =
        d > 0 ? glm::vec3(0.95f, 0.84f, 0.30f) : glm::vec3(0.30f, 0.80f, 0.92f);
    const glm::vec3 far_c = d > 0 ? glm::vec3(0.86f, 0.22f, 0.20f) : glm::vec3(0.16f, 0.30f, 0.86f);
    return glm::mix(near_c, far_c, t);
}

/// sRGB colour of a thickness `t` (mm): red below tolerance, yellow → green → blue up to range.
/// The same stops as thickness_color() in shaders/mesh.frag.
inline glm::vec3 thickness_color(float t, float range_mm, float tolerance_mm) {
    if (t < tolerance_mm) return {0.86f, 0.22f, 0.20f};
    const float f =
        std::clamp((t - tolerance_mm) / std::max(range_mm - tolerance_mm, 1e-6f), 0.0f, 1.0f);
    return f < 0.5f ? glm::mix(glm::vec3(0.95f, 0.84f, 0.30f), glm::vec3(0.30f, 0.74f, 0.42f), 2.0f * f)
                    : glm::mix(glm::vec3(0.30f, 0.74f, 0.42f), glm::vec3(0.20f, 0.45f, 0.85f), 2.0f * f - 1.0f);
}

}  // namespace crownprep::render
