#pragma once
// ShaderProgram: an RAII GLSL program; a compile or link failure is a message, not a crash.

#include <epoxy/gl.h>
#include <glm/glm.hpp>

#include <string>
#include <string_view>
#include <unordered_map>

#include "geometry/core/result.h"

namespace crownprep::render::gl {

class ShaderProgram {
public:
    ShaderProgram() = default;
    ~ShaderProgram();
    ShaderProgram(ShaderProgram&& other) noexcept;
    ShaderProgram& operator=(ShaderProgram&& other) noexcept;
    ShaderProgram(const ShaderProgram&) = delete;
    ShaderProgram& operator=(const ShaderProgram&) = delete;

    /// Compiles both stages and links them. `label` names the program in messages ("mesh").
    /// Errors: InvalidInput, with the stage ("vertex"/"fragment"/"link") and the driver's info log.
    [[nodiscard]] static geo::Result<ShaderProgram> create(std::string_view vertex_src,
                                                           std::string_view fragment_src,
                                                           std::string_view label = "shader");

    void use() const { glUseProgram(id_); }
    GLuint id() const { return id_; }
    bool valid() const { return id_ != 0; }

    /// Uniform setters; unknown names are ignored (the GLSL compiler may strip unused uniforms).
    void set(const char* name, float v) const;
    void set(const char* name, int v) const;
    void set(const char* name, const glm::vec2& v) const;
    void set(const char* name, const glm::vec3& v) const;
    void set(const char* name, const glm::vec4& v) const;
    void set(const char* name, const glm::mat3& v) const;
    void set(const char* name, const glm::mat4& v) const;

private:
    GLint location(const char* name) const;
    GLuint id_ = 0;
    mutable std::unordered_map<std::string, GLint> locations_;
};

}  // namespace crownprep::render::gl
