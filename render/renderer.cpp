#include "render/renderer.h"

#include "geometry/core/primitives.h"

#include <epoxy/gl.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "render/gl/framebuffer.h"
#include "render/shader_sources.h"

namespace crownprep::render {

namespace {

glm::vec3 srgb_to_linear(const glm::vec3& c) {
    return glm::pow(glm::clamp(c, 0.0f, 1.0f), glm::vec3(2.2f));
}

}  // namespace

geo::Result<std::unique_ptr<Renderer>> Renderer::create() {
    std::unique_ptr<Renderer> r(new Renderer());
    auto mesh =
        gl::ShaderProgram::create(shader_source("mesh.vert"), shader_source("mesh.frag"), "mesh");
    if (!mesh) return mesh.error();
    auto lines = gl::ShaderProgram::create(shader_source("lines.vert"), shader_source("lines.frag"),
                                           "lines");
    if (!lines) return lines.error();
    auto bg = gl::ShaderProgram::create(shader_source("background.vert"),
                                        shader_source("background.frag"), "background");
    if (!bg) return bg.error();
    auto image = gl::ShaderProgram::create(shader_source("image.vert"), shader_source("image.frag"),
                                           "image");
    if (!image) return image.error();
    r->image_ = std::move(*image);
    auto volume = gl::ShaderProgram::create(shader_source("volume.vert"),
                                            shader_source("volume.frag"), "volume");
    if (!volume) return volume.error();
    r->volume_ = std::move(*volume);
    r->mesh_ = std::move(*mesh);
    r->lines_ = std::move(*lines);
    r->background_ = std::move(*bg);
    r->marker_sphere_.set_data(
        prepare_mesh_data(geo::make_icosphere(3)) /* 1280 triangles: smooth at any marker size */);
    return r;
}

void Renderer::draw_object(const DrawObject& o) {
    mesh_.set("u_albedo", srgb_to_linear(o.material.color));
    mesh_.set("u_opacity", std::clamp(o.material.opacity, 0.0f, 1.0f));
    mesh_.set("u_gloss", o.material.gloss);
    mesh_.set("u_specular", o.material.specular);
    mesh_.set("u_model", o.model);
    const bool field = o.field.style != FieldStyle::None && o.mesh->has_field();
    mesh_.set("u_field_style", field ? static_cast<int>(o.field.style) : 0);
    mesh_.set("u_field_range", std::max(o.field.range_mm, 1e-4f));
    mesh_.set("u_field_tolerance", std::max(o.field.tolerance_mm, 0.0f));
    mesh_.set("u_field_bands", static_cast<float>(std::max(o.field.bands, 1)));
    o.mesh->draw();
}

void Renderer::draw_polyline(const Polyline& line, const glm::mat4& view_proj,
                             const glm::vec4& clip) {
    if (line.points.size() < 2) return;
    lines_.use();
    lines_.set("u_view_projection", view_proj);
    lines_.set("u_clip_plane", clip);
    lines_.set("u_color", line.color);
    line_vao_.bind();
    line_vbo_.upload(line.points.data(), line.points.size() * sizeof(glm::vec3), GL_STREAM_DRAW);
    gl::VertexArray::float_attribute(0, 3, sizeof(glm::vec3), 0);
    GLfloat range[2] = {1, 1};
    glGetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
    glLineWidth(std::clamp(line.width_px, 1.0f, range[1]));
    const GLenum mode = line.segments ? GL_LINES : line.closed ? GL_LINE_LOOP : GL_LINE_STRIP;
    glDrawArrays(mode, 0, static_cast<GLsizei>(line.points.size()));
    glLineWidth(1.0f);
    glBindVertexArray(0);
}

void Renderer::draw_volume(const VolumeView& volume, const Camera& camera,
                           const glm::mat4& view_proj) {
    if (!volume.texture) return;
    // The unit cube as 12 triangles (36 corners), wound outward.
    static const float kCube[] = {
        0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0, 1, 1, 0,  // z = 0
        0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 0, 1, 1, 1, 1, 0, 1, 1,  // z = 1
        0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1,  // y = 0
        0, 1, 0, 1, 1, 1, 1, 1, 0, 0, 1, 0, 0, 1, 1, 1, 1, 1,  // y = 1
        0, 0, 0, 0, 0, 1, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 1, 0,  // x = 0
        1, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 0, 1, 1, 1, 1, 0, 1,  // x = 1
    };
    const glm::mat4 world_to_tex = glm::inverse(volume.texture_to_world);
    const glm::vec3 eye_tex = glm::vec3(world_to_tex * glm::vec4(camera.eye(), 1.0f));
    // Headlight from the upper left of the camera, in texture coordinates.
    const glm::vec3 light_world =
        glm::normalize(camera.eye() - camera.target()) + 0.4f * camera.up();
    const glm::vec3 light_tex = glm::normalize(glm::mat3(world_to_tex) * light_world);
    volume_.use();
    volume_.set("u_view_projection", view_proj);
    volume_.set("u_texture_to_world", volume.texture_to_world);
    volume_.set("u_eye_tex", eye_tex);
    volume_.set("u_light_tex", light_tex);
    volume_.set("u_voxel", 1.0f / glm::vec3(glm::max(volume.dims, glm::ivec3(1))));
    volume_.set("u_preset", static_cast<int>(volume.preset));
    volume_.set("u_opacity", volume.opacity);
    const int longest = std::max({volume.dims.x, volume.dims.y, volume.dims.z});
    volume_.set("u_steps", std::clamp(2 * longest, 64, 1024));
    volume_.set("u_volume", 0);
    cube_vao_.bind();
    if (cube_vbo_.size_bytes() == 0)
        cube_vbo_.upload(kCube, sizeof kCube);
    else
        cube_vbo_.bind();
    gl::VertexArray::float_attribute(0, 3, 3 * sizeof(float), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_3D, volume.texture);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
    // Back faces: fragments exist even with the eye inside the box. A mirroring placement flips
    // the winding.
    glCullFace(glm::determinant(glm::mat3(volume.texture_to_world)) > 0.0f ? GL_FRONT : GL_BACK);
    glDrawArrays(GL_TRIANGLES, 0, 36);
    glDisable(GL_CULL_FACE);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glBindTexture(GL_TEXTURE_3D, 0);
    glBindVertexArray(0);
}

void Renderer::draw_planes(const std::vector<ImagePlane>& planes, const glm::mat4& view_proj,
                           const glm::vec4& clip) {
    if (planes.empty()) return;
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);  // crossing slices must not hide each other
    for (const auto& plane : planes) {
        if (!plane.texture) continue;
        image_.use();
        image_.set("u_view_projection", view_proj);
        image_.set("u_opacity", std::clamp(plane.opacity, 0.0f, 1.0f));
        image_.set("u_image", 0);
        const glm::vec2 uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        float vertices[4 * 5];
        for (int i = 0; i < 4; ++i) {
            vertices[5 * i + 0] = plane.corners[i].x;
            vertices[5 * i + 1] = plane.corners[i].y;
            vertices[5 * i + 2] = plane.corners[i].z;
            vertices[5 * i + 3] = uv[i].x;
            vertices[5 * i + 4] = uv[i].y;
        }
        plane_vao_.bind();
        plane_vbo_.upload(vertices, sizeof vertices, GL_STREAM_DRAW);
        gl::VertexArray::float_attribute(0, 3, 5 * sizeof(float), 0);
        gl::VertexArray::float_attribute(1, 2, 5 * sizeof(float), 3 * sizeof(float));
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, plane.texture);
        glDrawArrays(GL_TRIANGLE_FAN, 0, 4);
        glBindTexture(GL_TEXTURE_2D, 0);
        glBindVertexArray(0);
        Polyline frame;
        frame.points.assign(plane.corners.begin(), plane.corners.end());
        frame.closed = true;
        frame.color = plane.frame_color;
        frame.width_px = 1.5f;
        draw_polyline(frame, view_proj, clip);
    }
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
}

void Renderer::draw(const RenderScene& scene, const glm::ivec2& viewport) {
    const float aspect =
        static_cast<float>(viewport.x) / static_cast<float>(std::max(viewport.y, 1));
    const glm::mat4 view = scene.camera.view_matrix();
    const glm::mat4 proj = scene.camera.projection_matrix(aspect);
    const glm::vec4 clip = scene.clip.enabled
                               ? glm::vec4(glm::normalize(scene.clip.normal), scene.clip.offset)
                               : glm::vec4(0, 0, 0, 1);  // distance 1 everywhere: nothing clipped

    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glDepthMask(GL_TRUE);
    glClearColor(0, 0, 0, 1);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    // Background.
    glDisable(GL_DEPTH_TEST);
    background_.use();
    background_.set("u_top", scene.background.top);
    background_.set("u_bottom", scene.background.bottom);
    empty_vao_.bind();
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_CLIP_DISTANCE0);

    mesh_.use();
    mesh_.set("u_view", view);
    mesh_.set("u_projection", proj);
    mesh_.set("u_model", glm::mat4(1.0f));
    mesh_.set("u_clip_plane", clip);
    mesh_.set("u_clip_enabled", scene.clip.enabled ? 1 : 0);
    mesh_.set("u_clip_view_normal", glm::mat3(view) * glm::normalize(scene.clip.normal));
    mesh_.set("u_cap_albedo", srgb_to_linear(scene.clip.cap_color));
    mesh_.set("u_rim", scene.rim);
    mesh_.set("u_exposure", scene.exposure);

    // Opaque objects.
    std::vector<const DrawObject*> transparent;
    for (const auto& o : scene.objects) {
        if (!o.visible || !o.mesh || o.material.opacity <= 0.0f) continue;
        if (o.material.opacity < 0.999f) {
            transparent.push_back(&o);
            continue;
        }
        draw_object(o);
    }

    // Markers (never clipped: a pick stays visible).
    glDisable(GL_CLIP_DISTANCE0);
    mesh_.set("u_field_style", 0);
    auto draw_marker = [&](const Marker& m, float opacity) {
        glm::mat4 model = glm::translate(glm::mat4(1.0f), m.position) *
                          glm::scale(glm::mat4(1.0f), glm::vec3(std::max(m.radius, 1e-4f)));
        mesh_.set("u_model", model);
        mesh_.set("u_albedo", srgb_to_linear(m.color));
        mesh_.set("u_opacity", opacity);
        mesh_.set("u_gloss", 0.7f);
        mesh_.set("u_specular", 0.6f);
        marker_sphere_.draw();
    };
    for (const auto& m : scene.markers) draw_marker(m, 1.0f);
    mesh_.set("u_model", glm::mat4(1.0f));
    glEnable(GL_CLIP_DISTANCE0);

    // Polylines.
    const glm::mat4 view_proj = proj * view;
    for (const auto& line : scene.polylines) draw_polyline(line, view_proj, clip);
    // Hidden parts of lines and markers that ask for it: faint, on top (depth test reversed), so a
    // margin running under the crown's bulge still reads as one closed loop.
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    glDepthFunc(GL_GREATER);
    for (const auto& line : scene.polylines) {
        if (!line.show_hidden) continue;
        Polyline ghost = line;
        ghost.color.a *= 0.35f;
        ghost.width_px = std::max(1.0f, 0.6f * line.width_px);
        draw_polyline(ghost, view_proj, clip);
    }
    mesh_.use();
    glDisable(GL_CLIP_DISTANCE0);
    for (const auto& m : scene.markers)
        if (m.show_hidden) draw_marker(m, 0.35f);
    mesh_.set("u_model", glm::mat4(1.0f));
    glEnable(GL_CLIP_DISTANCE0);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    draw_planes(scene.planes, view_proj, glm::vec4(0, 0, 0, 1));
    if (scene.volume) draw_volume(*scene.volume, scene.camera, view_proj);
    mesh_.use();

    // Transparent objects, farthest first; each: depth pre-pass, then blended colour.
    if (!transparent.empty()) {
        const glm::vec3 eye = scene.camera.eye();
        std::sort(transparent.begin(), transparent.end(),
                  [&](const DrawObject* a, const DrawObject* b) {
                      glm::vec3 ca = glm::vec3(
                          a->model *
                          glm::vec4(0.5f * (a->mesh->bounds_min() + a->mesh->bounds_max()), 1.0f));
                      glm::vec3 cb = glm::vec3(
                          b->model *
                          glm::vec4(0.5f * (b->mesh->bounds_min() + b->mesh->bounds_max()), 1.0f));
                      return glm::distance(ca, eye) > glm::distance(cb, eye);
                  });
        mesh_.use();
        glEnable(GL_BLEND);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        // Push ghosts slightly back so a surface they share with an opaque object (a scan's crown
        // over the tooth) shows the opaque one cleanly instead of speckling.
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(2.0f, 64.0f);
        for (const DrawObject* o : transparent) {
            glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
            glDepthMask(GL_TRUE);
            glDepthFunc(GL_LESS);
            draw_object(*o);
            glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
            glDepthMask(GL_FALSE);
            glDepthFunc(GL_LEQUAL);
            draw_object(*o);
        }
        glDisable(GL_POLYGON_OFFSET_FILL);
        glDepthMask(GL_TRUE);
        glDepthFunc(GL_LESS);
        glDisable(GL_BLEND);
    }
    glDisable(GL_CLIP_DISTANCE0);
    glUseProgram(0);
}

geo::Result<std::vector<std::uint8_t>> Renderer::render_rgba(const RenderScene& scene,
                                                             const glm::ivec2& size, int samples) {
    auto fb = gl::Framebuffer::create(size.x, size.y, samples);
    if (!fb) return fb.error();
    fb->bind_for_drawing();
    draw(scene, size);
    auto pixels = fb->read_rgba();
    // Alpha is coverage bookkeeping from blending; a PNG of the view is opaque.
    for (std::size_t i = 3; i < pixels.size(); i += 4) pixels[i] = 255;
    return pixels;
}

}  // namespace crownprep::render
