#include "render/view/camera.h"

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::render {
namespace {

TEST(Camera, NamedViewsLookAlongTheToothFrame) {
    Camera c;
    c.fit({0, 0, 0}, 5.0f);
    c.set_view(NamedView::Occlusal);
    EXPECT_NEAR(glm::distance(c.forward(), glm::vec3(0, 0, -1)), 0.0f, 1e-5f);
    EXPECT_NEAR(glm::distance(c.up(), glm::vec3(0, 1, 0)), 0.0f, 1e-5f);  // lingual up
    c.set_view(NamedView::Buccal);
    EXPECT_NEAR(glm::distance(c.forward(), glm::vec3(0, 1, 0)), 0.0f, 1e-5f);
    c.set_view(NamedView::Mesial);
    EXPECT_NEAR(glm::distance(c.forward(), glm::vec3(-1, 0, 0)), 0.0f, 1e-5f);
    EXPECT_NEAR(glm::distance(c.up(), glm::vec3(0, 0, 1)), 0.0f, 1e-5f);
    EXPECT_EQ(parse_named_view("distal"), NamedView::Distal);
    EXPECT_FALSE(parse_named_view("sideways"));
}

TEST(Camera, PickRayThroughCentreHitsIcosphereAtExpectedPoint) {
    const double r = 4.0;
    geo::TriangleBvh bvh(fixtures::icosphere(5, r));
    Camera c;
    c.fit({0, 0, 0}, static_cast<float>(r));
    c.set_view(NamedView::Occlusal);
    const glm::ivec2 viewport(1600, 1000);
    Ray ray = c.pick_ray({800.0, 500.0}, viewport);
    EXPECT_NEAR(glm::length(ray.direction), 1.0, 1e-12);
    auto hit = bvh.intersect({ray.origin.x, ray.origin.y, ray.origin.z},
                             {ray.direction.x, ray.direction.y, ray.direction.z});
    ASSERT_TRUE(hit);
    // Straight down the axis: the top of the sphere (a vertex of the icosphere? no: z is not a
    // vertex axis, so allow the chord sag of a level-5 sphere).
    EXPECT_NEAR(hit->point.x(), 0.0, 1e-5);
    EXPECT_NEAR(hit->point.y(), 0.0, 1e-5);
    EXPECT_NEAR(hit->point.z(), r, 2e-3 * r);
    // The surface point is exact: it lies on the ray.
    Eigen::Vector3d o(ray.origin.x, ray.origin.y, ray.origin.z), d(ray.direction.x, ray.direction.y, ray.direction.z);
    EXPECT_NEAR((o + hit->t * d - hit->point).norm(), 0.0, 1e-9);
}

TEST(Camera, ProjectInvertsPickRay) {
    Camera c;
    c.fit({1, 2, 3}, 6.0f);
    c.set_view(NamedView::Iso);
    c.orbit(0.3f, -0.2f);
    const glm::ivec2 vp(1600, 1000);
    for (glm::dvec2 px : {glm::dvec2(10, 20), glm::dvec2(800, 500), glm::dvec2(1590.5, 3.25)}) {
        Ray ray = c.pick_ray(px, vp);
        glm::dvec2 back = c.project(ray.origin + 17.0 * ray.direction, vp);
        EXPECT_NEAR(back.x, px.x, 1e-3);
        EXPECT_NEAR(back.y, px.y, 1e-3);
    }
}

TEST(Camera, OrbitKeepsDistanceAndZoomClamps) {
    Camera c;
    c.fit({0, 0, 0}, 2.0f);
    const float d = c.distance();
    c.orbit(1.0f, 0.5f);
    EXPECT_NEAR(glm::length(c.eye() - c.target()), d, 1e-4f);
    for (int i = 0; i < 100; ++i) c.zoom(0.5f);
    EXPECT_GT(c.distance(), 0.0f);
    c.pan(100, 0, 1000);
    EXPECT_GT(glm::length(c.target()), 0.0f);
}

}  // namespace
}  // namespace crownprep::render
