#pragma once
// Texture2D: an RGBA8 2-D texture (CBCT slices in the 3-D view and in the slice panes). Move-only,
// deleted with its owner; needs a current GL context for every call.

#include <epoxy/gl.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace crownprep::render::gl {

class Texture2D {
  public:
    Texture2D() = default;
    ~Texture2D() { reset(); }
    Texture2D(Texture2D&& o) noexcept
        : id_(std::exchange(o.id_, 0)), width_(o.width_), height_(o.height_) {}
    Texture2D& operator=(Texture2D&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = std::exchange(o.id_, 0);
            width_ = o.width_;
            height_ = o.height_;
        }
        return *this;
    }
    Texture2D(const Texture2D&) = delete;
    Texture2D& operator=(const Texture2D&) = delete;

    /// Uploads `width`×`height` RGBA8 pixels, first row = texture row 0. Linear filtering, clamped
    /// (a slice is magnified many times on screen; nearest would show voxel blocks as blocks,
    /// which `nearest` keeps for a clinician who wants to see the raw voxels).
    void upload(const std::vector<std::uint8_t>& rgba, int width, int height,
                bool nearest = false) {
        if (!id_) glGenTextures(1, &id_);
        glBindTexture(GL_TEXTURE_2D, id_);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        if (width != width_ || height != height_)
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                         rgba.data());
        else
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE,
                            rgba.data());
        const GLint filter = nearest ? GL_NEAREST : GL_LINEAR;
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glBindTexture(GL_TEXTURE_2D, 0);
        width_ = width;
        height_ = height;
    }
    void reset() {
        if (id_) glDeleteTextures(1, &id_);
        id_ = 0;
        width_ = height_ = 0;
    }
    GLuint id() const { return id_; }
    int width() const { return width_; }
    int height() const { return height_; }

  private:
    GLuint id_ = 0;
    int width_ = 0, height_ = 0;
};

}  // namespace crownprep::render::gl

namespace crownprep::render::gl {

/// A single-channel 16-bit 3-D texture (a CT volume for ray marching): unsigned normalised, so a
/// sample reads value / 65535. Move-only; needs a current GL context.
class Texture3D {
  public:
    Texture3D() = default;
    ~Texture3D() { reset(); }
    Texture3D(Texture3D&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
    Texture3D& operator=(Texture3D&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = std::exchange(o.id_, 0);
        }
        return *this;
    }
    Texture3D(const Texture3D&) = delete;
    Texture3D& operator=(const Texture3D&) = delete;

    /// Uploads nx·ny·nz samples, x fastest. Trilinear filtering, clamped to the edge.
    void upload(const std::vector<std::uint16_t>& samples, int nx, int ny, int nz) {
        if (!id_) glGenTextures(1, &id_);
        glBindTexture(GL_TEXTURE_3D, id_);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
        glTexImage3D(GL_TEXTURE_3D, 0, GL_R16, nx, ny, nz, 0, GL_RED, GL_UNSIGNED_SHORT,
                     samples.data());
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
            glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
        glBindTexture(GL_TEXTURE_3D, 0);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    }
    void reset() {
        if (id_) glDeleteTextures(1, &id_);
        id_ = 0;
    }
    GLuint id() const { return id_; }

  private:
    GLuint id_ = 0;
};

}  // namespace crownprep::render::gl
