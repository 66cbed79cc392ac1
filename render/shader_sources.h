#pragma once
// The GLSL sources of shaders/, embedded into the library at build time.

#include <string_view>
#include <vector>

namespace crownprep::render {

/// Source text of the shader file `name` ("mesh.vert"); empty when there is no such file.
std::string_view shader_source(std::string_view name);
/// Names of all embedded shader files.
std::vector<std::string_view> shader_names();

}  // namespace crownprep::render
