// Frame time of a ~1.3M-triangle scene through the renderer (background, full shading, MSAA)
// against a bare glDrawElements of the same buffers with a trivial shader, offscreen at
// 1600×1000 with glFinish per frame. On llvmpipe this measures the CPU rasteriser.
#include <benchmark/benchmark.h>

#include <epoxy/gl.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cstdio>

#include "app/gui/gl_context.h"
#include "fixtures/fixtures.h"
#include "render/gl/framebuffer.h"
#include "render/gl/gl_check.h"
#include "render/gl/shader_program.h"
#include "render/renderer.h"
#include "render/shader_sources.h"

namespace {

using namespace crownprep;

struct Bench {
    std::unique_ptr<gui::OffscreenContext> context;
    std::unique_ptr<render::Renderer> renderer;
    std::unique_ptr<render::MeshRenderable> mesh;
    render::gl::ShaderProgram flat;
    render::RenderScene scene;
    std::string error;
};

Bench& bench() {
    static Bench b = [] {
        Bench s;
        auto ctx = gui::OffscreenContext::create();
        if (!ctx) {
            s.error = ctx.error().message;
            return s;
        }
        s.context = std::move(*ctx);
        std::fprintf(stderr, "context: %s\n", s.context->description().c_str());
        auto r = render::Renderer::create();
        if (!r) {
            s.error = r.error().message;
            return s;
        }
        s.renderer = std::move(*r);
        auto flat = render::gl::ShaderProgram::create(render::shader_source("flat.vert"),
                                                      render::shader_source("flat.frag"), "flat");
        if (!flat) {
            s.error = flat.error().message;
            return s;
        }
        s.flat = std::move(*flat);
        auto data = render::prepare_mesh_data(fixtures::icosphere(8, 5.0));  // 1,310,720 triangles
        std::fprintf(stderr, "scene: %zu triangles\n", data.num_triangles());
        s.mesh = std::make_unique<render::MeshRenderable>(std::move(data));
        s.mesh->upload_if_dirty();
        render::Material enamel;
        { render::DrawObject d; d.mesh = s.mesh.get(); d.material = enamel; s.scene.objects.push_back(d); }
        s.scene.camera.fit({0, 0, 0}, 5.0f);
        s.scene.camera.set_view(render::NamedView::Iso);
        return s;
    }();
    return b;
}

void BM_RendererFrame(benchmark::State& state) {
    Bench& b = bench();
    if (!b.error.empty()) {
        state.SkipWithError(b.error.c_str());
        return;
    }
    auto fb = render::gl::Framebuffer::create(1600, 1000, static_cast<int>(state.range(0)));
    if (!fb) {
        state.SkipWithError(fb.error().message.c_str());
        return;
    }
    for (auto _ : state) {
        fb->bind_for_drawing();
        b.renderer->draw(b.scene, {1600, 1000});
        fb->resolve();
        glFinish();
    }
    state.counters["triangles"] = static_cast<double>(b.mesh->num_triangles());
}

void BM_BareDrawElements(benchmark::State& state) {
    Bench& b = bench();
    if (!b.error.empty()) {
        state.SkipWithError(b.error.c_str());
        return;
    }
    auto fb = render::gl::Framebuffer::create(1600, 1000, static_cast<int>(state.range(0)));
    if (!fb) {
        state.SkipWithError(fb.error().message.c_str());
        return;
    }
    const glm::mat4 vp = b.scene.camera.projection_matrix(1.6f) * b.scene.camera.view_matrix();
    for (auto _ : state) {
        fb->bind_for_drawing();
        glEnable(GL_DEPTH_TEST);
        glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        b.flat.use();
        b.flat.set("u_view_projection", vp);
        b.mesh->draw();
        fb->resolve();
        glFinish();
    }
    state.counters["triangles"] = static_cast<double>(b.mesh->num_triangles());
}

// Arg = MSAA samples. Median over repetitions.
BENCHMARK(BM_RendererFrame)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(5)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_BareDrawElements)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->Iterations(5)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
