#pragma once
// Renderer: draws a RenderScene into the bound framebuffer: gradient background, opaque objects,
// markers and polylines, then transparent objects back to front (depth pre-pass + blended pass,
// so each shows its nearest layer as a clean ghost), with an optional section plane.

#include <cstdint>
#include <memory>
#include <vector>

#include "geometry/core/result.h"
#include "render/gl/buffers.h"
#include "render/gl/shader_program.h"
#include "render/mesh_renderable.h"
#include "render/render_scene.h"

namespace crownprep::render {

class Renderer {
public:
    /// Compiles the embedded shaders. Needs a current GL 3.3 core context.
    /// Errors: InvalidInput (a shader failed: the message holds the stage and info log).
    [[nodiscard]] static geo::Result<std::unique_ptr<Renderer>> create();

    /// Draws into the currently bound framebuffer of `viewport` pixels (viewport set by caller).
    void draw(const RenderScene& scene, const glm::ivec2& viewport);

    /// Renders offscreen with `samples`× MSAA and returns RGBA8, top row first.
    /// Errors: InvalidInput (size), Internal (framebuffer).
    [[nodiscard]] geo::Result<std::vector<std::uint8_t>> render_rgba(const RenderScene& scene,
                                                                     const glm::ivec2& size,
                                                                     int samples = 8);

private:
    Renderer() = default;
    void draw_object(const DrawObject& o);
    void draw_polyline(const Polyline& line, const glm::mat4& view_proj, const glm::vec4& clip);
    void draw_volume(const VolumeView& volume, const Camera& camera, const glm::mat4& view_proj);
    void draw_planes(const std::vector<ImagePlane>& planes, const glm::mat4& view_proj, const glm::vec4& clip);

    gl::ShaderProgram mesh_;
    gl::ShaderProgram lines_;
    gl::ShaderProgram background_;
    gl::ShaderProgram image_;
    gl::ShaderProgram volume_;
    gl::VertexArray cube_vao_;
    gl::Buffer cube_vbo_{GL_ARRAY_BUFFER};
    gl::VertexArray empty_vao_;
    gl::VertexArray line_vao_;
    gl::Buffer line_vbo_{GL_ARRAY_BUFFER};
    gl::VertexArray plane_vao_;
    gl::Buffer plane_vbo_{GL_ARRAY_BUFFER};
    MeshRenderable marker_sphere_;
};

}  // namespace crownprep::render
