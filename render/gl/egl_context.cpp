#include "render/gl/egl_context.h"

#include <epoxy/egl.h>

#include <string>

namespace crownprep::render::gl {

namespace {

struct Attempt {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLSurface surface = EGL_NO_SURFACE;
};

std::string egl_error_text() {
    return "EGL error 0x" + [] {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(eglGetError()));
        return std::string(buf);
    }();
}

bool try_display(EGLDisplay display, bool surfaceless, Attempt& out, std::string& why) {
    if (display == EGL_NO_DISPLAY) { why = "no display"; return false; }
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) { why = "eglInitialize failed, " + egl_error_text(); return false; }
    if (!eglBindAPI(EGL_OPENGL_API)) { why = "no desktop OpenGL API"; eglTerminate(display); return false; }
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, surfaceless ? 0 : EGL_PBUFFER_BIT,
                                     EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                                     EGL_DEPTH_SIZE, 24, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1) {
        why = "no RGBA8 OpenGL config";
        eglTerminate(display);
        return false;
    }
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(display, config, EGL_NO_CONTEXT, ctx_attribs);
    if (ctx == EGL_NO_CONTEXT) {
        why = "no OpenGL 3.3 core context, " + egl_error_text();
        eglTerminate(display);
        return false;
    }
    EGLSurface surface = EGL_NO_SURFACE;
    if (!surfaceless) {
        const EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        surface = eglCreatePbufferSurface(display, config, pb);
        if (surface == EGL_NO_SURFACE) {
            why = "no pbuffer, " + egl_error_text();
            eglDestroyContext(display, ctx);
            eglTerminate(display);
            return false;
        }
    }
    if (!eglMakeCurrent(display, surface, surface, ctx)) {
        why = "eglMakeCurrent failed, " + egl_error_text();
        if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
        eglDestroyContext(display, ctx);
        eglTerminate(display);
        return false;
    }
    out = {display, ctx, surface};
    return true;
}

}  // namespace

EglContext::~EglContext() {
    auto display = static_cast<EGLDisplay>(display_);
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (surface_) eglDestroySurface(display, static_cast<EGLSurface>(surface_));
    if (context_) eglDestroyContext(display, static_cast<EGLContext>(context_));
    eglTerminate(display);
}

geo::Result<std::unique_ptr<EglContext>> EglContext::create() {
    std::string reasons;
    Attempt a;
    bool ok = false;
    // 1. Mesa's surfaceless platform: needs no X server, no GPU device node.
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless") &&
        epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_base")) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        std::string why;
        ok = try_display(d, /*surfaceless=*/true, a, why);
        if (!ok) reasons += "surfaceless: " + why + "; ";
    } else {
        reasons += "surfaceless: EGL_MESA_platform_surfaceless missing; ";
    }
    // 2. The default display with a tiny pbuffer.
    if (!ok) {
        std::string why;
        ok = try_display(eglGetDisplay(EGL_DEFAULT_DISPLAY), /*surfaceless=*/false, a, why);
        if (!ok) reasons += "default display: " + why;
    }
    if (!ok)
        return geo::make_error(geo::ErrorCode::Unsupported,
                               "no headless OpenGL 3.3 context via EGL (" + reasons +
                                   "); install libegl1 and libegl-mesa0");
    std::unique_ptr<EglContext> c(new EglContext());
    c->display_ = a.display;
    c->context_ = a.context;
    c->surface_ = a.surface;
    return c;
}

bool EglContext::make_current() const {
    return eglMakeCurrent(static_cast<EGLDisplay>(display_), static_cast<EGLSurface>(surface_),
                          static_cast<EGLSurface>(surface_), static_cast<EGLContext>(context_));
}

}  // namespace crownprep::render::gl
