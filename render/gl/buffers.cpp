#include "render/gl/buffers.h"

namespace crownprep::render::gl {

Buffer& Buffer::operator=(Buffer&& o) noexcept {
    if (this != &o) {
        reset();
        target_ = o.target_;
        id_ = std::exchange(o.id_, 0);
        size_ = o.size_;
    }
    return *this;
}

void Buffer::upload(const void* data, std::size_t bytes, GLenum usage) {
    if (!id_) glGenBuffers(1, &id_);
    glBindBuffer(target_, id_);
    glBufferData(target_, static_cast<GLsizeiptr>(bytes), data, usage);
    size_ = bytes;
}

void Buffer::reset() {
    if (id_) glDeleteBuffers(1, &id_);
    id_ = 0;
    size_ = 0;
}

VertexArray& VertexArray::operator=(VertexArray&& o) noexcept {
    if (this != &o) {
        reset();
        id_ = std::exchange(o.id_, 0);
    }
    return *this;
}

void VertexArray::bind() {
    if (!id_) glGenVertexArrays(1, &id_);
    glBindVertexArray(id_);
}

void VertexArray::reset() {
    if (id_) glDeleteVertexArrays(1, &id_);
    id_ = 0;
}

void VertexArray::float_attribute(GLuint index, GLint components, GLsizei stride, std::size_t offset) {
    glEnableVertexAttribArray(index);
    glVertexAttribPointer(index, components, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(offset));  // NOLINT: GL's offset-as-pointer API
}

}  // namespace crownprep::render::gl
