#include "render/gl/gl_check.h"

#include <epoxy/gl.h>

namespace crownprep::render::gl {

namespace {
const char* error_name(GLenum e) {
    switch (e) {
        case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
        default: return "GL error";
    }
}
}  // namespace

std::string take_gl_errors(const char* where) {
    std::string out;
    for (int i = 0; i < 16; ++i) {  // bounded: a lost context can report errors forever
        GLenum e = glGetError();
        if (e == GL_NO_ERROR) break;
        out += out.empty() ? std::string(where) + ": " : std::string(", ");
        out += error_name(e);
    }
    return out;
}

std::string context_description() {
    auto str = [](GLenum name) {
        const auto* s = reinterpret_cast<const char*>(glGetString(name));
        return s ? std::string(s) : std::string("?");
    };
    return str(GL_RENDERER) + " / " + str(GL_VERSION);
}

}  // namespace crownprep::render::gl
