#pragma once
// EglContext: a headless OpenGL 3.3 core context (no display, no window) through libepoxy's EGL:
// Mesa's surfaceless platform first, then the default display with a 1×1 pbuffer. Draw into a
// gl::Framebuffer. Used by `crownprep render`, the GL tests and the benchmarks.

#include <memory>

#include "geometry/core/result.h"

namespace crownprep::render::gl {

class EglContext {
public:
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    /// Creates the context and makes it current on this thread.
    /// Errors: Unsupported (no EGL, no desktop-GL 3.3 core config), with each attempt's reason.
    [[nodiscard]] static geo::Result<std::unique_ptr<EglContext>> create();

    /// Makes the context current on the calling thread.
    bool make_current() const;

private:
    EglContext() = default;
    void* display_ = nullptr;
    void* context_ = nullptr;
    void* surface_ = nullptr;
};

}  // namespace crownprep::render::gl
