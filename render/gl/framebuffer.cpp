#include "render/gl/framebuffer.h"

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

namespace crownprep::render::gl {

namespace {
constexpr int kMaxSize = 16384;
}

Framebuffer::~Framebuffer() { release(); }

Framebuffer::Framebuffer(Framebuffer&& o) noexcept { *this = std::move(o); }

Framebuffer& Framebuffer::operator=(Framebuffer&& o) noexcept {
    if (this != &o) {
        release();
        width_ = o.width_;
        height_ = o.height_;
        samples_ = o.samples_;
        msaa_fbo_ = std::exchange(o.msaa_fbo_, 0);
        msaa_color_ = std::exchange(o.msaa_color_, 0);
        msaa_depth_ = std::exchange(o.msaa_depth_, 0);
        resolve_fbo_ = std::exchange(o.resolve_fbo_, 0);
        resolve_tex_ = std::exchange(o.resolve_tex_, 0);
    }
    return *this;
}

geo::Result<Framebuffer> Framebuffer::create(int width, int height, int samples) {
    Framebuffer fb;
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    fb.samples_ = std::clamp(samples, 0, static_cast<int>(max_samples));
    if (fb.samples_ == 1) fb.samples_ = 0;
    fb.width_ = width;
    fb.height_ = height;
    if (auto r = fb.allocate(); !r) return r.error();
    return fb;
}

geo::Result<void> Framebuffer::resize(int width, int height) {
    if (width == width_ && height == height_ && msaa_fbo_) return {};
    release();
    width_ = width;
    height_ = height;
    return allocate();
}

geo::Result<void> Framebuffer::allocate() {
    if (width_ <= 0 || height_ <= 0 || width_ > kMaxSize || height_ > kMaxSize)
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               "framebuffer size " + std::to_string(width_) + "x" +
                                   std::to_string(height_) + " is outside 1.." + std::to_string(kMaxSize));
    GLint prev = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &prev);

    glGenFramebuffers(1, &msaa_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
    glGenRenderbuffers(1, &msaa_color_);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_color_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA8, width_, height_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color_);
    glGenRenderbuffers(1, &msaa_depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_DEPTH_COMPONENT24, width_, height_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth_);
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);

    glGenFramebuffers(1, &resolve_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
    glGenTextures(1, &resolve_tex_);
    glBindTexture(GL_TEXTURE_2D, resolve_tex_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width_, height_, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, resolve_tex_, 0);
    GLenum resolve_status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindTexture(GL_TEXTURE_2D, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(prev));

    if (status != GL_FRAMEBUFFER_COMPLETE || resolve_status != GL_FRAMEBUFFER_COMPLETE) {
        release();
        return geo::make_error(geo::ErrorCode::Internal,
                               "offscreen framebuffer incomplete (status 0x" +
                                   std::to_string(status) + "); try fewer MSAA samples");
    }
    return {};
}

void Framebuffer::release() {
    if (msaa_fbo_) glDeleteFramebuffers(1, &msaa_fbo_);
    if (resolve_fbo_) glDeleteFramebuffers(1, &resolve_fbo_);
    if (msaa_color_) glDeleteRenderbuffers(1, &msaa_color_);
    if (msaa_depth_) glDeleteRenderbuffers(1, &msaa_depth_);
    if (resolve_tex_) glDeleteTextures(1, &resolve_tex_);
    msaa_fbo_ = resolve_fbo_ = msaa_color_ = msaa_depth_ = resolve_tex_ = 0;
}

void Framebuffer::bind_for_drawing() const {
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
    glViewport(0, 0, width_, height_);
}

void Framebuffer::resolve() const {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void Framebuffer::blit_to(GLuint draw_fbo, int dst_width, int dst_height) const {
    resolve();
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, draw_fbo);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, dst_width, dst_height, GL_COLOR_BUFFER_BIT,
                      GL_LINEAR);
    glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo);
}

std::vector<std::uint8_t> Framebuffer::read_rgba() const {
    resolve();
    const auto row = static_cast<std::size_t>(width_) * 4;
    std::vector<std::uint8_t> pixels(row * static_cast<std::size_t>(height_));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    // GL's origin is bottom-left; images are stored top row first.
    std::vector<std::uint8_t> tmp(row);
    for (int y = 0; y < height_ / 2; ++y) {
        std::uint8_t* a = pixels.data() + static_cast<std::size_t>(y) * row;
        std::uint8_t* b = pixels.data() + static_cast<std::size_t>(height_ - 1 - y) * row;
        std::memcpy(tmp.data(), a, row);
        std::memcpy(a, b, row);
        std::memcpy(b, tmp.data(), row);
    }
    return pixels;
}

}  // namespace crownprep::render::gl
