#include "render/renderer.h"

#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
#include "render/gl/texture.h"
#include "render/gl_test_context.h"

namespace crownprep::render {
namespace {

struct Rgb {
    int r, g, b;
};

Rgb at(const std::vector<std::uint8_t>& px, int w, int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 4;
    return {px[i], px[i + 1], px[i + 2]};
}

class RendererTest : public ::testing::Test {
  protected:
    void SetUp() override {
        CROWNPREP_REQUIRE_GL();
        auto r = Renderer::create();
        ASSERT_TRUE(r) << r.error().message;
        renderer = std::move(*r);
        sphere = std::make_unique<MeshRenderable>(prepare_mesh_data(fixtures::icosphere(4, 5.0)));
        {
            DrawObject d;
            d.mesh = sphere.get();
            scene.objects.push_back(d);
        }
        scene.camera.fit({0, 0, 0}, 5.0f);
        scene.camera.set_view(NamedView::Iso);
    }
    std::unique_ptr<Renderer> renderer;
    std::unique_ptr<MeshRenderable> sphere;
    RenderScene scene;
    const int w = 320, h = 200;
};

TEST_F(RendererTest, IcosphereIsToothColouredOnGradientBackground) {
    auto px = renderer->render_rgba(scene, {w, h}, 4);
    ASSERT_TRUE(px) << px.error().message;
    ASSERT_EQ(px->size(), static_cast<std::size_t>(w * h * 4));
    // Centre: a warm, bright ivory (red >= green >= blue, clearly lighter than the background).
    Rgb c = at(*px, w, w / 2, h / 2);
    EXPECT_GT(c.r, 150);
    EXPECT_GE(c.r, c.g - 2);
    EXPECT_GT(c.g, c.b);
    // Corners: the gradient, lighter at the top, dark and blue-grey.
    Rgb tl = at(*px, w, 1, 1), bl = at(*px, w, 1, h - 2), tr = at(*px, w, w - 2, 1);
    EXPECT_LT(tl.r, 110);
    EXPECT_GT(tl.b, tl.r);
    EXPECT_GT(tl.r + tl.g + tl.b, bl.r + bl.g + bl.b);
    EXPECT_NEAR(tl.r, tr.r, 12);
    EXPECT_GT(c.r, tl.r + 60);
}

TEST_F(RendererTest, HiddenAndTransparentObjects) {
    scene.objects[0].visible = false;
    auto hidden = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(hidden);
    Rgb c = at(*hidden, w, w / 2, h / 2);
    EXPECT_LT(c.r, 110);  // background only
    scene.objects[0].visible = true;
    scene.objects[0].material.opacity = 0.4f;
    auto ghost = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(ghost);
    Rgb g = at(*ghost, w, w / 2, h / 2);
    EXPECT_GT(g.r, c.r + 20);  // blended over the background
    EXPECT_LT(g.r, 230);
}

TEST_F(RendererTest, ClipPlaneCutsAndCapsTheSolid) {
    scene.camera.set_view(NamedView::Buccal);  // looking along +y
    scene.clip.enabled = true;
    scene.clip.normal = {0, -1, 0};  // keep y >= -1: the near half is cut away
    scene.clip.offset = 1.0f;
    scene.clip.cap_color = {0.2f, 0.8f, 0.2f};
    auto px = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(px) << px.error().message;
    Rgb c = at(*px, w, w / 2, h / 2);
    EXPECT_GT(c.g, c.r + 40) << "the cut face shows the cap colour";
}

TEST_F(RendererTest, MarkersAndLinesDraw) {
    scene.objects.clear();
    scene.markers.push_back({{0, 0, 0}, 2.0f, {0.1f, 0.3f, 1.0f}, false});
    scene.polylines.push_back({{{-5, 0, -5}, {5, 0, 5}}, {1, 0, 0, 1}, false, false, false, 3.0f});
    auto px = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(px);
    Rgb c = at(*px, w, w / 2, h / 2);
    EXPECT_GT(c.b, c.r);
}

TEST_F(RendererTest, BadSizeIsAnError) {
    auto px = renderer->render_rgba(scene, {0, 10}, 4);
    ASSERT_FALSE(px);
    EXPECT_EQ(px.error().code, geo::ErrorCode::InvalidInput);
}

TEST_F(RendererTest, DeviationFieldColoursTheSurface) {
    const std::size_t nv = sphere->data().num_vertices();
    scene.objects[0].field.style = FieldStyle::Deviation;
    scene.objects[0].field.range_mm = 0.25f;
    scene.objects[0].field.tolerance_mm = 0.03f;
    auto render_with = [&](float value) {
        sphere->set_field(std::vector<float>(nv, value));
        auto px = renderer->render_rgba(scene, {w, h}, 0);
        EXPECT_TRUE(px);
        return at(*px, w, w / 2, h / 2);
    };
    const Rgb outside = render_with(0.3f), inside = render_with(-0.3f), ok = render_with(0.0f);
    EXPECT_GT(outside.r, outside.g + 60) << "beyond +range is red";
    EXPECT_GT(inside.b, inside.r + 60) << "beyond -range is blue";
    EXPECT_GT(ok.g, ok.r + 20) << "within tolerance is green";
    EXPECT_GT(ok.g, ok.b + 20);
    const Rgb none = render_with(kFieldNoData);
    EXPECT_GE(none.r, none.g - 2) << "no data keeps the material colour";
    EXPECT_GT(none.g, none.b);
    // Bands: two layers differ in brightness.
    scene.objects[0].field.style = FieldStyle::Bands;
    scene.objects[0].field.bands = 2;
    const Rgb first = render_with(0.25f), second = render_with(0.75f);
    EXPECT_NE(first.r + first.g + first.b, second.r + second.g + second.b);
}

TEST_F(RendererTest, ImagePlaneShowsItsTexture) {
    scene.objects.clear();
    gl::Texture2D texture;
    std::vector<std::uint8_t> red(8 * 8 * 4);
    for (std::size_t i = 0; i < red.size(); i += 4)
        red[i] = 255, red[i + 1] = 20, red[i + 2] = 20, red[i + 3] = 255;
    texture.upload(red, 8, 8);
    ImagePlane plane;
    plane.corners = {glm::vec3(-5, -5, 0), glm::vec3(5, -5, 0), glm::vec3(5, 5, 0),
                     glm::vec3(-5, 5, 0)};
    plane.texture = texture.id();
    plane.opacity = 1.0f;
    scene.planes.push_back(plane);
    auto px = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(px);
    const Rgb c = at(*px, w, w / 2, h / 2);
    EXPECT_GT(c.r, 200);
    EXPECT_LT(c.g, 80);
}

TEST_F(RendererTest, VolumeRayMarchingShowsABrightBallAndLeavesAirClear) {
    scene.objects.clear();
    const int n = 32;
    std::vector<std::uint16_t> samples(static_cast<std::size_t>(n) * n * n);
    std::size_t i = 0;
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const float dx = x - 15.5f, dy = y - 15.5f, dz = z - 15.5f;
                const int hu = dx * dx + dy * dy + dz * dz < 10.0f * 10.0f
                                   ? 2800
                                   : -1000;  // enamel ball in air
                samples[i++] = static_cast<std::uint16_t>(hu + 32768);
            }
    gl::Texture3D texture;
    texture.upload(samples, n, n, n);
    VolumeView view;
    view.texture = texture.id();
    view.dims = {n, n, n};
    // Texture [0,1]^3 onto the box [-5, 5]^3 mm.
    view.texture_to_world = glm::translate(glm::mat4(1.0f), glm::vec3(-5.0f)) *
                            glm::scale(glm::mat4(1.0f), glm::vec3(10.0f));
    scene.volume = view;
    auto px = renderer->render_rgba(scene, {w, h}, 0);
    ASSERT_TRUE(px);
    const Rgb c = at(*px, w, w / 2, h / 2), corner = at(*px, w, 2, 2);
    EXPECT_GT(c.r + c.g + c.b, 3 * 150) << "the ball shows, lit";
    EXPECT_LT(corner.r + corner.g + corner.b, 3 * 110) << "air stays clear";
}

}  // namespace
}  // namespace crownprep::render
