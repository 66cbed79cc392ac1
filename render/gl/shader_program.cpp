#include "render/gl/shader_program.h"

#include <glm/gtc/type_ptr.hpp>

#include <utility>

namespace crownprep::render::gl {

namespace {

std::string shader_log(GLuint shader) {
    GLint len = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetShaderInfoLog(shader, len, nullptr, log.data());
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
}

std::string program_log(GLuint program) {
    GLint len = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetProgramInfoLog(program, len, nullptr, log.data());
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
}

geo::Result<GLuint> compile(GLenum stage, std::string_view src, std::string_view label) {
    const char* stage_name = stage == GL_VERTEX_SHADER ? "vertex" : "fragment";
    if (src.empty())
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               std::string(label) + " " + stage_name + " shader: empty source");
    GLuint shader = glCreateShader(stage);
    const char* ptr = src.data();
    auto len = static_cast<GLint>(src.size());
    glShaderSource(shader, 1, &ptr, &len);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        std::string log = shader_log(shader);
        glDeleteShader(shader);
        return geo::make_error(geo::ErrorCode::InvalidInput, std::string(label) + " " + stage_name +
                                                                 " shader failed to compile:\n" + log);
    }
    return shader;
}

}  // namespace

ShaderProgram::~ShaderProgram() {
    if (id_) glDeleteProgram(id_);
}

ShaderProgram::ShaderProgram(ShaderProgram&& other) noexcept
    : id_(std::exchange(other.id_, 0)), locations_(std::move(other.locations_)) {}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& other) noexcept {
    if (this != &other) {
        if (id_) glDeleteProgram(id_);
        id_ = std::exchange(other.id_, 0);
        locations_ = std::move(other.locations_);
    }
    return *this;
}

geo::Result<ShaderProgram> ShaderProgram::create(std::string_view vertex_src,
                                                 std::string_view fragment_src,
                                                 std::string_view label) {
    auto vs = compile(GL_VERTEX_SHADER, vertex_src, label);
    if (!vs) return vs.error();
    auto fs = compile(GL_FRAGMENT_SHADER, fragment_src, label);
    if (!fs) {
        glDeleteShader(*vs);
        return fs.error();
    }
    GLuint program = glCreateProgram();
    glAttachShader(program, *vs);
    glAttachShader(program, *fs);
    glLinkProgram(program);
    glDetachShader(program, *vs);
    glDetachShader(program, *fs);
    glDeleteShader(*vs);
    glDeleteShader(*fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        std::string log = program_log(program);
        glDeleteProgram(program);
        return geo::make_error(geo::ErrorCode::InvalidInput,
                               std::string(label) + " program failed to link:\n" + log);
    }
    ShaderProgram p;
    p.id_ = program;
    return p;
}

GLint ShaderProgram::location(const char* name) const {
    auto it = locations_.find(name);
    if (it != locations_.end()) return it->second;
    GLint loc = glGetUniformLocation(id_, name);
    locations_.emplace(name, loc);
    return loc;
}

void ShaderProgram::set(const char* name, float v) const { glUniform1f(location(name), v); }
void ShaderProgram::set(const char* name, int v) const { glUniform1i(location(name), v); }
void ShaderProgram::set(const char* name, const glm::vec2& v) const { glUniform2fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::vec3& v) const { glUniform3fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::vec4& v) const { glUniform4fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::mat3& v) const {
    glUniformMatrix3fv(location(name), 1, GL_FALSE, glm::value_ptr(v));
}
void ShaderProgram::set(const char* name, const glm::mat4& v) const {
    glUniformMatrix4fv(location(name), 1, GL_FALSE, glm::value_ptr(v));
}

}  // namespace crownprep::render::gl
