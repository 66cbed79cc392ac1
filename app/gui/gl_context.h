#pragma once
// OffscreenContext: an OpenGL 3.3 core context without a visible window, for `crownprep render`,
// the GL tests and the benchmarks. EGL (surfaceless, then pbuffer) first, so no display is needed;
// a hidden GLFW window when EGL is unavailable (needs an X display, e.g. xvfb-run).

#include <memory>
#include <string>

#include "geometry/core/result.h"

struct GLFWwindow;

namespace crownprep::render::gl {
class EglContext;
}

namespace crownprep::gui {

class OffscreenContext {
public:
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    /// Creates the context and makes it current. Errors: Unsupported, with why each way failed.
    [[nodiscard]] static geo::Result<std::unique_ptr<OffscreenContext>> create();

    /// "EGL" or "GLFW (hidden window)", plus the GL renderer string.
    const std::string& description() const { return description_; }

private:
    OffscreenContext() = default;
    std::unique_ptr<render::gl::EglContext> egl_;
    GLFWwindow* window_ = nullptr;
    std::string description_;
};

}  // namespace crownprep::gui
