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

glm::vec3 srgb_to_linear(const glm::vec3& c) { return glm::pow(glm::clamp(c, 0.0f, 1.0f), glm::vec3(2.2f)); }

}  // namespace

geo::Result<std::unique_ptr<Renderer>> Renderer::create() {
    std::unique_ptr<Renderer> r(new Renderer());
    auto mesh = gl::ShaderProgram::create(shader_source("mesh.vert"), shader_source("mesh.frag"), "mesh");
    if (!mesh) return mesh.error();
    auto lines = gl::ShaderProgram::create(shader_source("lines.vert"), shader_source("lines.frag"), "lines");
    if (!lines) return lines.error();
    auto bg = gl::ShaderProgram::create(shader_source("background.vert"),
                                        shader_source("background.frag"), "background");
    if (!bg) return bg.error();
    r->mesh_ = std::move(*mesh);
    r->lines_ = std::move(*lines);
    r->background_ = std::move(*bg);
    r->marker_sphere_.set_data(prepare_mesh_data(geo::make_icosphere(3))  /* 1280 triangles: smooth at any marker size */);
    return r;
}

void Renderer::draw_object(const DrawObject& o) {
    mesh_.set("u_albedo", srgb_to_linear(o.material.color));
    mesh_.set("u_opacity", std::clamp(o.material.opacity, 0.0f, 1.0f));
    mesh_.set("u_gloss", o.material.gloss);
    mesh_.set("u_specular", o.material.specular);
    o.mesh->draw();
}

void Renderer::draw_polyline(const Polyline& line, const glm::mat4& view_proj, const glm::vec4& clip) {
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
    glDrawArrays(line.closed ? GL_LINE_LOOP : GL_LINE_STRIP, 0, static_cast<GLsizei>(line.points.size()));
    glLineWidth(1.0f);
    glBindVertexArray(0);
}

void Renderer::draw(const RenderScene& scene, const glm::ivec2& viewport) {
    const float aspect = static_cast<float>(viewport.x) / static_cast<float>(std::max(viewport.y, 1));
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
    for (const auto& m : scene.markers) {
        glm::mat4 model = glm::translate(glm::mat4(1.0f), m.position) *
                          glm::scale(glm::mat4(1.0f), glm::vec3(std::max(m.radius, 1e-4f)));
        mesh_.set("u_model", model);
        mesh_.set("u_albedo", srgb_to_linear(m.color));
        mesh_.set("u_opacity", 1.0f);
        mesh_.set("u_gloss", 0.7f);
        mesh_.set("u_specular", 0.6f);
        marker_sphere_.draw();
    }
    mesh_.set("u_model", glm::mat4(1.0f));
    glEnable(GL_CLIP_DISTANCE0);

    // Polylines.
    const glm::mat4 view_proj = proj * view;
    for (const auto& line : scene.polylines) draw_polyline(line, view_proj, clip);

    // Transparent objects, farthest first; each: depth pre-pass, then blended colour.
    if (!transparent.empty()) {
        const glm::vec3 eye = scene.camera.eye();
        std::sort(transparent.begin(), transparent.end(), [&](const DrawObject* a, const DrawObject* b) {
            glm::vec3 ca = 0.5f * (a->mesh->bounds_min() + a->mesh->bounds_max());
            glm::vec3 cb = 0.5f * (b->mesh->bounds_min() + b->mesh->bounds_max());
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
