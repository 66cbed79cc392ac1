// Runs the real `crownprep gui` under the current display (xvfb-run in CI) with a script that
// picks a known pixel and takes screenshots, then checks the state it reports and what it drew.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stb_image.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "fixtures/fixtures.h"
#include "geometry/io/mesh_io.h"
#include "geometry/spatial/bvh.h"

namespace crownprep {
namespace {

namespace fs = std::filesystem;

int run(const std::string& cmd) {
    int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

struct Image {
    int w = 0, h = 0;
    std::vector<unsigned char> rgb;
    std::array<int, 3> at(int x, int y) const {
        const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 3;
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

Image load_png(const fs::path& p) {
    Image img;
    int n = 0;
    unsigned char* data = stbi_load(p.c_str(), &img.w, &img.h, &n, 3);
    if (data) {
        img.rgb.assign(data, data + static_cast<std::size_t>(img.w) * img.h * 3);
        stbi_image_free(data);
    }
    return img;
}

class GuiScriptTest : public ::testing::Test {
protected:
    void SetUp() override {
        if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY"))
            GTEST_SKIP() << "no display: run under xvfb-run -a -s \"-screen 0 1600x1000x24\"";
        dir = fixtures::temp_dir("gui_gl");
        mesh_path = dir / "sphere_tooth.stl";
        geo::TriMesh sphere = fixtures::icosphere(5, radius);
        auto w = geo::write_mesh(mesh_path, sphere);
        ASSERT_TRUE(w) << w.error().message;
    }
    fs::path dir, mesh_path;
    const double radius = 5.0;
};

TEST_F(GuiScriptTest, PicksTheSurfacePointUnderAPixelAndScreenshots) {
    const fs::path script = dir / "pick.txt", state = dir / "state.json";
    const fs::path shot = dir / "view.png", window_shot = dir / "window.png";
    {
        std::ofstream s(script);
        s << "# open, look down the occlusal axis, pick the centre and a point off-centre\n"
          << "size 1600 1000\n"
          << "open " << mesh_path.string() << "\n"
          << "view occlusal\n"
          << "fit\n"
          << "wait 2\n"
          << "pick 900 430\n"
          << "pick 800 500\n"
          << "screenshot " << shot.string() << "\n"
          << "screenshot-window " << window_shot.string() << "\n"
          << "wait 2\n"
          << "state " << state.string() << "\n"
          << "quit\n";
    }
    const std::string cmd = std::string(CROWNPREP_BINARY) + " gui --script " + script.string() +
                            " > " + (dir / "out.log").string() + " 2>&1";
    ASSERT_EQ(run("timeout 120 " + cmd), 0) << "see " << (dir / "out.log");

    std::ifstream in(state);
    ASSERT_TRUE(in) << "no state written";
    nlohmann::json j = nlohmann::json::parse(in);
    ASSERT_EQ(j["objects"].size(), 1u);
    EXPECT_EQ(j["objects"][0]["triangles"].get<int>(), 20 * 1024);
    ASSERT_EQ(j["picks"].size(), 2u);
    ASSERT_FALSE(j["pick"].is_null());
    EXPECT_EQ(j["pick"]["object"], "sphere_tooth");

    // The centre pixel of the window looks straight down -z: the top of the sphere.
    auto p = j["pick"]["point_mm"];
    EXPECT_NEAR(p[0].get<double>(), 0.0, 1e-3);
    EXPECT_NEAR(p[1].get<double>(), 0.0, 1e-3);
    EXPECT_NEAR(p[2].get<double>(), radius, 2e-3 * radius);

    // Both picks lie exactly on the mesh surface (BVH closest distance ~ 0), on the near side.
    auto mesh = geo::read_mesh(mesh_path);
    ASSERT_TRUE(mesh);
    geo::TriangleBvh bvh(*mesh);
    for (const auto& pick : j["picks"]) {
        Eigen::Vector3d q(pick["point_mm"][0].get<double>(), pick["point_mm"][1].get<double>(),
                          pick["point_mm"][2].get<double>());
        auto cp = bvh.closest_point(q);
        ASSERT_TRUE(cp);
        EXPECT_LT(cp->distance, 1e-5) << "pick is off the surface";
        EXPECT_GT(q.z(), 0.0);
    }
    // The off-centre pick (right of and above the centre) lies at +x and, with lingual up, +y.
    auto first = j["picks"][0]["point_mm"];
    EXPECT_GT(first[0].get<double>(), 0.5);
    EXPECT_GT(first[1].get<double>(), 0.3);

    // The screenshot shows the object in the middle and the background at the corners.
    Image img = load_png(shot);
    ASSERT_EQ(img.w, 1600);
    ASSERT_EQ(img.h, 1000);
    auto c = img.at(760, 560), corner = img.at(3, 3);  // beside the pick marker at the centre
    EXPECT_GT(c[0], corner[0] + 60) << "object not visible in the centre";
    EXPECT_LT(corner[0], 110);
    Image win = load_png(window_shot);
    EXPECT_EQ(win.w, 1600);
}

TEST_F(GuiScriptTest, BadScriptIsAUsageError) {
    const fs::path script = dir / "bad.txt";
    std::ofstream(script) << "frobnicate 3\n";
    EXPECT_EQ(run(std::string(CROWNPREP_BINARY) + " gui --script " + script.string() + " 2>/dev/null"), 1);
}

TEST_F(GuiScriptTest, MissingFileIsLoggedAndTheWindowSurvives) {
    const fs::path script = dir / "missing.txt", state = dir / "state.json";
    std::ofstream(script) << "open " << (dir / "nope.stl").string() << "\nwait 2\nstate " << state.string()
                          << "\nquit\n";
    // The load failure is reported (exit 3) but never crashes; the state still comes out.
    EXPECT_EQ(run("timeout 60 " + std::string(CROWNPREP_BINARY) + " gui --script " + script.string() +
                  " > /dev/null 2>&1"),
              3);
    std::ifstream in(state);
    ASSERT_TRUE(in);
    nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["objects"].size(), 0u);
    EXPECT_GE(j["errors"].size(), 1u);
}

}  // namespace
}  // namespace crownprep
