#include "render/renderer.h"

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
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
        { DrawObject d; d.mesh = sphere.get(); scene.objects.push_back(d); }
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

}  // namespace
}  // namespace crownprep::render
