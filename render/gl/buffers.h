#pragma once
// RAII wrappers for GL buffer objects and vertex arrays (move-only; deleted with their owner).

#include <epoxy/gl.h>

#include <cstddef>
#include <utility>

namespace crownprep::render::gl {

/// A GL buffer object (GL_ARRAY_BUFFER or GL_ELEMENT_ARRAY_BUFFER).
class Buffer {
public:
    explicit Buffer(GLenum target = GL_ARRAY_BUFFER) : target_(target) {}
    ~Buffer() { reset(); }
    Buffer(Buffer&& o) noexcept : target_(o.target_), id_(std::exchange(o.id_, 0)), size_(o.size_) {}
    Buffer& operator=(Buffer&& o) noexcept;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;

    /// Uploads `bytes` bytes (creating the buffer on first use); GL_STATIC_DRAW by default.
    void upload(const void* data, std::size_t bytes, GLenum usage = GL_STATIC_DRAW);
    void bind() const { glBindBuffer(target_, id_); }
    void reset();
    GLuint id() const { return id_; }
    std::size_t size_bytes() const { return size_; }

private:
    GLenum target_;
    GLuint id_ = 0;
    std::size_t size_ = 0;
};

/// A vertex array object.
class VertexArray {
public:
    VertexArray() = default;
    ~VertexArray() { reset(); }
    VertexArray(VertexArray&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
    VertexArray& operator=(VertexArray&& o) noexcept;
    VertexArray(const VertexArray&) = delete;
    VertexArray& operator=(const VertexArray&) = delete;

    /// Binds the VAO, creating it on first use.
    void bind();
    void reset();
    GLuint id() const { return id_; }

    /// Declares float attribute `index` (`components` wide) at `offset` bytes in the bound
    /// GL_ARRAY_BUFFER with `stride` bytes per vertex. The VAO must be bound.
    static void float_attribute(GLuint index, GLint components, GLsizei stride, std::size_t offset);

private:
    GLuint id_ = 0;
};

}  // namespace crownprep::render::gl
