#pragma once
// Framebuffer: an offscreen multisampled colour + depth target with a single-sample resolve
// target, for the window's 3D view, offscreen renders and screenshots.

#include <epoxy/gl.h>

#include <cstdint>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::render::gl {

class Framebuffer {
public:
    Framebuffer() = default;
    ~Framebuffer();
    Framebuffer(Framebuffer&& o) noexcept;
    Framebuffer& operator=(Framebuffer&& o) noexcept;
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;

    /// Creates a `width` × `height` pixel target with `samples` MSAA samples (clamped to
    /// GL_MAX_SAMPLES; 0 or 1 = no MSAA). Errors: InvalidInput (size), Internal (incomplete FBO).
    [[nodiscard]] static geo::Result<Framebuffer> create(int width, int height, int samples = 4);

    /// Recreates the attachments when the size changed; keeps the sample count.
    [[nodiscard]] geo::Result<void> resize(int width, int height);

    /// Binds the multisampled target for drawing and sets the viewport.
    void bind_for_drawing() const;
    /// Resolves MSAA into the single-sample target.
    void resolve() const;
    /// Resolves and copies into `draw_fbo` (0 = the window) at the same size.
    void blit_to(GLuint draw_fbo, int dst_width, int dst_height) const;
    /// Resolves and reads the image: RGBA8, top row first (`width·height·4` bytes).
    std::vector<std::uint8_t> read_rgba() const;

    int width() const { return width_; }
    int height() const { return height_; }
    int samples() const { return samples_; }
    GLuint resolve_texture() const { return resolve_tex_; }

private:
    [[nodiscard]] geo::Result<void> allocate();
    void release();
    int width_ = 0, height_ = 0, samples_ = 0;
    GLuint msaa_fbo_ = 0, msaa_color_ = 0, msaa_depth_ = 0;
    GLuint resolve_fbo_ = 0, resolve_tex_ = 0;
};

}  // namespace crownprep::render::gl
