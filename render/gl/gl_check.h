#pragma once
// Reading the GL error state into messages (the only place glGetError is interpreted).

#include <string>

namespace crownprep::render::gl {

/// Drains glGetError(); returns "" when there was none, else "where: GL_INVALID_ENUM, ...".
std::string take_gl_errors(const char* where);

/// "renderer / version" of the current context, for logs ("llvmpipe (LLVM 15) / 3.3 (Core) Mesa").
std::string context_description();

}  // namespace crownprep::render::gl
