#pragma once
// The reached state as JSON, for scripted GUI tests: loaded objects, picks (mm), camera, log.

#include <glm/glm.hpp>

#include <string>

#include "app/gui/app_state.h"

namespace crownprep::gui {

std::string state_to_json(const AppState& state, const glm::ivec2& window_size,
                          const glm::ivec2& framebuffer_size);

}  // namespace crownprep::gui
