#pragma once
// Picking: the exact surface point under a pixel, by casting the camera ray through the BVH of
// every visible mesh (not a depth-buffer read), honouring the section plane.

#include <glm/glm.hpp>

#include <optional>

#include "app/gui/app_state.h"

namespace crownprep::gui {

/// The nearest visible surface point under `pixel` (continuous framebuffer pixels, top-left
/// origin) of a `viewport`-sized view; nullopt when the ray hits nothing.
std::optional<Pick> pick_surface(const AppState& state, const glm::dvec2& pixel, const glm::ivec2& viewport);

}  // namespace crownprep::gui
