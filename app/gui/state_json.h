#pragma once
// The window's reached state as JSON (`state PATH` in a script): objects, picks, camera, log, the
// plan's stages and every tool's state. What the GUI tests check.

#include <glm/glm.hpp>

#include <string>

#include "app/gui/app_state.h"

namespace crownprep::gui {

class ToolSet;
class ToolContext;

std::string state_to_json(const AppState& state, const ToolSet& tools, const ToolContext& ctx,
                          const glm::ivec2& window_size, const glm::ivec2& framebuffer_size);

}  // namespace crownprep::gui
