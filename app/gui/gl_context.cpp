#include "app/gui/gl_context.h"

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>

#include "render/gl/egl_context.h"
#include "render/gl/gl_check.h"

namespace crownprep::gui {

namespace {
std::string g_glfw_error;
void on_glfw_error(int code, const char* text) {
    g_glfw_error = "GLFW error " + std::to_string(code) + ": " + (text ? text : "");
}
}  // namespace

OffscreenContext::~OffscreenContext() {
    egl_.reset();
    if (window_) {
        glfwDestroyWindow(window_);
        glfwTerminate();
    }
}

geo::Result<std::unique_ptr<OffscreenContext>> OffscreenContext::create() {
    std::unique_ptr<OffscreenContext> ctx(new OffscreenContext());
    auto egl = render::gl::EglContext::create();
    if (egl) {
        ctx->egl_ = std::move(*egl);
        ctx->description_ = "EGL, " + render::gl::context_description();
        return ctx;
    }
    std::string why = egl.error().message;
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit())
        return geo::make_error(geo::ErrorCode::Unsupported,
                               why + "; and no hidden GLFW window either (" + g_glfw_error +
                                   "): run under xvfb-run or install libegl-mesa0");
    glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    ctx->window_ = glfwCreateWindow(64, 64, "crownprep offscreen", nullptr, nullptr);
    if (!ctx->window_) {
        glfwTerminate();
        return geo::make_error(geo::ErrorCode::Unsupported,
                               why + "; and no GL 3.3 core GLFW window (" + g_glfw_error + ")");
    }
    glfwMakeContextCurrent(ctx->window_);
    ctx->description_ = "GLFW (hidden window), " + render::gl::context_description();
    return ctx;
}

}  // namespace crownprep::gui
