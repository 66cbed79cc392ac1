#pragma once
// One offscreen GL context per GL test binary, made the way `crownprep render` makes it (EGL
// surfaceless, then a hidden GLFW window); tests GTEST_SKIP with the reason when none can be made.

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "app/gui/gl_context.h"

namespace crownprep::testing {

inline gui::OffscreenContext* gl_context(std::string* why = nullptr) {
    static std::string reason;
    static std::unique_ptr<gui::OffscreenContext> ctx = [] {
        auto c = gui::OffscreenContext::create();
        if (!c) {
            reason = c.error().message;
            return std::unique_ptr<gui::OffscreenContext>();
        }
        return std::move(*c);
    }();
    if (why) *why = reason;
    return ctx.get();
}

}  // namespace crownprep::testing

/// Skips the current test with a clear message when no GL 3.3 context can be created.
#define CROWNPREP_REQUIRE_GL()                                                                  \
    do {                                                                                        \
        std::string why_;                                                                       \
        if (!::crownprep::testing::gl_context(&why_))                                           \
            GTEST_SKIP() << "no OpenGL 3.3 context (" << why_                                   \
                         << "); run under xvfb-run or install libegl-mesa0";                    \
    } while (0)
