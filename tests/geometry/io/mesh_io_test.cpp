// Round trips in every format, glTF scenes, format detection and atomic writes.

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using namespace crownprep::fixtures;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string bytes(static_cast<std::size_t>(fs::file_size(p)), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return bytes;
}

/// Every vertex of `b` lies within `tol` of a vertex of `a` (same count).
void expect_same_points(const geo::TriMesh& a, const geo::TriMesh& b, double tol) {
    ASSERT_EQ(a.n_vertices(), b.n_vertices());
    const auto ba = geo::bounding_box(a), bb = geo::bounding_box(b);
    EXPECT_LT((ba.min - bb.min).norm(), tol);
    EXPECT_LT((ba.max - bb.max).norm(), tol);
    for (auto v : b.vertices()) {
        double best = 1e300;
        for (auto u : a.vertices()) best = std::min(best, (a.point(u) - b.point(v)).norm());
        EXPECT_LT(best, tol);
    }
}

struct FormatCase {
    const char* file;
    bool binary;
};

class RoundTrip : public ::testing::TestWithParam<FormatCase> {};

TEST_P(RoundTrip, IcosphereKeepsFacesPositionsAndClosedness) {
    const auto dir = temp_dir("roundtrip");
    const geo::TriMesh sphere = icosphere(2, 5.0);  // 320 faces, radius 5 mm
    const fs::path path = dir / GetParam().file;
    auto w = geo::write_mesh(path, sphere, {.binary = GetParam().binary});
    ASSERT_TRUE(w) << w.error().message;
    geo::Report report;
    auto r = geo::read_mesh(path, &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(report.empty()) << report.warnings.front();
    EXPECT_EQ(r->n_faces(), sphere.n_faces());
    expect_same_points(sphere, *r, 5.0 * 1e-6);
    const auto info = geo::analyze_mesh(*r);
    EXPECT_TRUE(info.closed);
    ASSERT_TRUE(info.volume_mm3.has_value());
    EXPECT_NEAR(*info.volume_mm3, geo::analyze_mesh(sphere).volume_mm3.value(), 1e-3);
    EXPECT_GT(*info.volume_mm3, 0.0);
}

INSTANTIATE_TEST_SUITE_P(AllFormats, RoundTrip,
                         ::testing::Values(FormatCase{"m.stl", true},
                                           FormatCase{"m_ascii.stl", false},
                                           FormatCase{"m.ply", true},
                                           FormatCase{"m_ascii.ply", false},
                                           FormatCase{"m.obj", false}, FormatCase{"m.off", false},
                                           FormatCase{"m.gltf", true}, FormatCase{"m.glb", true}),
                         [](const auto& param_info) {
                             std::string n = param_info.param.file;
                             for (char& c : n)
                                 if (c == '.') c = '_';
                             return n;
                         });

TEST(RoundTrip, OpenCylinderStaysOpen) {
    const auto dir = temp_dir("roundtrip_open");
    const auto cyl = open_cylinder(4.0, 6.0, 32);
    for (const char* name : {"c.stl", "c.ply", "c.obj", "c.off", "c.glb"}) {
        ASSERT_TRUE(geo::write_mesh(dir / name, cyl));
        auto r = geo::read_mesh(dir / name);
        ASSERT_TRUE(r) << r.error().message;
        const auto info = geo::analyze_mesh(*r);
        EXPECT_FALSE(info.closed) << name;
        EXPECT_EQ(info.boundary_loops, 2u) << name;
        EXPECT_EQ(r->n_faces(), 64u) << name;
    }
}

TEST(RoundTrip, TextFormatsKeepDoublesExactly) {
    const auto dir = temp_dir("roundtrip_exact");
    const auto sphere = icosphere(1, 7.3);
    for (const char* name : {"s.obj", "s.off"}) {
        ASSERT_TRUE(geo::write_mesh(dir / name, sphere));
        auto r = geo::read_mesh(dir / name);
        ASSERT_TRUE(r) << r.error().message;
        expect_same_points(sphere, *r, 1e-12);
    }
}

TEST(ReadScene, GltfObjectsKeepNamesColoursAndPositions) {
    const auto dir = temp_dir("scene");
    std::vector<geo::SceneObject> scene;
    scene.push_back({"prep", cube(2.0), {0.9f, 0.8f, 0.7f, 1.f}});
    geo::TriMesh moved = tetrahedron();
    for (auto v : moved.vertices()) moved.set_point(v, moved.point(v) + OpenMesh::Vec3d(10, 0, 0));
    scene.push_back({"antagonist", moved, {0.2f, 0.4f, 0.6f, 0.5f}});
    for (const char* name : {"scene.gltf", "scene.glb"}) {
        ASSERT_TRUE(geo::write_scene(dir / name, scene));
        geo::Report report;
        auto r = geo::read_scene(dir / name, &report);
        ASSERT_TRUE(r) << r.error().message;
        ASSERT_EQ(r->size(), 2u);
        EXPECT_EQ((*r)[0].name, "prep");
        EXPECT_EQ((*r)[1].name, "antagonist");
        EXPECT_EQ((*r)[0].mesh.n_faces(), 12u);
        EXPECT_EQ((*r)[1].mesh.n_faces(), 4u);
        for (int k = 0; k < 4; ++k) {
            EXPECT_FLOAT_EQ((*r)[0].rgba[k], scene[0].rgba[k]);
            EXPECT_FLOAT_EQ((*r)[1].rgba[k], scene[1].rgba[k]);
        }
        EXPECT_NEAR(geo::bounding_box((*r)[1].mesh).min.x(), 10.0, 1e-6);
        // read_mesh merges the objects and says so.
        geo::Report merged_report;
        auto merged = geo::read_mesh(dir / name, &merged_report);
        ASSERT_TRUE(merged);
        EXPECT_EQ(merged->n_faces(), 16u);
        EXPECT_FALSE(merged_report.empty());
    }
}

TEST(ReadScene, NonGltfIsOneObjectNamedAfterTheStem) {
    const auto dir = temp_dir("scene_stl");
    ASSERT_TRUE(geo::write_mesh(dir / "lower_36.stl", cube()));
    auto r = geo::read_scene(dir / "lower_36.stl");
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->size(), 1u);
    EXPECT_EQ((*r)[0].name, "lower_36");
}

TEST(ReadScene, GltfNodeTransformsAreApplied) {
    // A hand-written glTF: one triangle, node translated by (1, 2, 3) and scaled by 2.
    const auto dir = temp_dir("gltf_node");
    // 3 float VEC3 positions (0,0,0) (1,0,0) (0,1,0), no indices: base64 of 36 bytes.
    const std::string gltf = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
      "nodes":[{"name":"tri","mesh":0,"translation":[1,2,3],"scale":[2,2,2]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                    "min":[0,0,0],"max":[1,1,0]}],
      "bufferViews":[{"buffer":0,"byteLength":36}],
      "buffers":[{"byteLength":36,
        "uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    std::ofstream(dir / "t.gltf") << gltf;
    auto r = geo::read_scene(dir / "t.gltf");
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->size(), 1u);
    EXPECT_EQ((*r)[0].name, "tri");
    const auto box = geo::bounding_box((*r)[0].mesh);
    EXPECT_NEAR(box.min.x(), 1.0, 1e-9);
    EXPECT_NEAR(box.max.x(), 3.0, 1e-9);
    EXPECT_NEAR(box.max.y(), 4.0, 1e-9);
    EXPECT_NEAR(box.min.z(), 3.0, 1e-9);
}

TEST(MeshFormat, ByExtensionCaseInsensitive) {
    EXPECT_EQ(*geo::mesh_format_for("a/B.STL"), geo::MeshFormat::Stl);
    EXPECT_EQ(*geo::mesh_format_for("x.Ply"), geo::MeshFormat::Ply);
    EXPECT_EQ(*geo::mesh_format_for("x.OBJ"), geo::MeshFormat::Obj);
    EXPECT_EQ(*geo::mesh_format_for("x.off"), geo::MeshFormat::Off);
    EXPECT_EQ(*geo::mesh_format_for("x.glTF"), geo::MeshFormat::Gltf);
    EXPECT_EQ(*geo::mesh_format_for("x.GLB"), geo::MeshFormat::Glb);
    auto bad = geo::mesh_format_for("x.3mf");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, geo::ErrorCode::Unsupported);
    EXPECT_NE(bad.error().message.find(".3mf"), std::string::npos);
}

TEST(MeshFormat, SniffsFilesWithoutExtension) {
    const auto dir = temp_dir("sniff");
    const auto m = cube();
    const std::pair<const char*, geo::MeshFormat> cases[] = {
        {"b.stl", geo::MeshFormat::Stl},   {"p.ply", geo::MeshFormat::Ply},
        {"o.obj", geo::MeshFormat::Obj},   {"f.off", geo::MeshFormat::Off},
        {"g.gltf", geo::MeshFormat::Gltf}, {"g.glb", geo::MeshFormat::Glb}};
    for (const auto& [name, format] : cases) {
        ASSERT_TRUE(geo::write_mesh(dir / name, m));
        const fs::path bare = dir / (std::string(name).substr(0, 1) + "_" + geo::to_string(format));
        fs::rename(dir / name, bare);
        auto f = geo::mesh_format_for(bare);
        ASSERT_TRUE(f) << f.error().message;
        EXPECT_EQ(*f, format) << name;
        auto r = geo::read_mesh(bare);
        ASSERT_TRUE(r) << r.error().message;
        EXPECT_EQ(r->n_faces(), 12u) << name;
    }
    ASSERT_TRUE(geo::write_mesh(dir / "a.stl", m, {.binary = false}));
    fs::rename(dir / "a.stl", dir / "ascii_stl");
    EXPECT_EQ(*geo::mesh_format_for(dir / "ascii_stl"), geo::MeshFormat::Stl);
}

TEST(WriteMesh, MissingFolderFailsAndLeavesNothing) {
    const auto dir = temp_dir("atomic_missing");
    const fs::path target = dir / "no_such_folder" / "m.stl";
    auto w = geo::write_mesh(target, cube());
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, geo::ErrorCode::Io);
    EXPECT_FALSE(fs::exists(target.parent_path()));
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(WriteMesh, FailedWriteLeavesTheOldFileIntact) {
    const auto dir = temp_dir("atomic_keep");
    const fs::path target = dir / "m.stl";
    ASSERT_TRUE(geo::write_mesh(target, cube()));
    const std::string before = slurp(target);
    // An empty mesh is refused: nothing is written and the old file stays.
    auto w = geo::write_mesh(target, geo::TriMesh{});
    ASSERT_FALSE(w);
    EXPECT_EQ(slurp(target), before);
    // A rename that cannot happen (target is a non-empty folder) leaves no temporary behind.
    const fs::path blocked = dir / "blocked.stl";
    fs::create_directories(blocked / "inside");
    auto w2 = geo::write_mesh(blocked, cube());
    ASSERT_FALSE(w2);
    EXPECT_EQ(w2.error().code, geo::ErrorCode::Io);
    std::size_t entries = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
    EXPECT_EQ(entries, 2u);  // m.stl and blocked.stl/
    EXPECT_EQ(slurp(target), before);
}

TEST(WriteMesh, UnknownExtensionIsUnsupported) {
    const auto dir = temp_dir("write_ext");
    auto w = geo::write_mesh(dir / "m.3mf", cube());
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, geo::ErrorCode::Unsupported);
    auto s = geo::write_scene(dir / "m.stl", {{"a", cube(), {1, 1, 1, 1}}});
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, geo::ErrorCode::Unsupported);
}

TEST(ReadMesh, WeldingCanBeTurnedOff) {
    const auto dir = temp_dir("noweld");
    ASSERT_TRUE(geo::write_mesh(dir / "c.stl", cube()));
    geo::MeshReadOptions opt;
    opt.weld_stl = false;
    auto arrays = geo::read_mesh_arrays(dir / "c.stl", nullptr, opt);
    ASSERT_TRUE(arrays);
    EXPECT_EQ(arrays->num_vertices(), 36u);
    auto welded = geo::read_mesh_arrays(dir / "c.stl");
    ASSERT_TRUE(welded);
    EXPECT_EQ(welded->num_vertices(), 8u);
}

TEST(ReadMesh, ToleranceWeldMergesNearlyEqualCorners) {
    const auto dir = temp_dir("tolweld");
    geo::TriMesh c = cube(2.0);
    ASSERT_TRUE(geo::write_mesh(dir / "c.obj", c));
    // Binary STL of the same cube with one corner nudged by 1e-5 mm in one facet only.
    geo::MeshArrays soup = geo::to_arrays(c);
    soup.positions.push_back(soup.positions[soup.triangles[0][0]] + Eigen::Vector3d(1e-5, 0, 0));
    soup.triangles[0][0] = static_cast<std::uint32_t>(soup.positions.size() - 1);
    auto nudged = geo::build_trimesh(soup);
    ASSERT_TRUE(nudged);
    ASSERT_TRUE(geo::write_mesh(dir / "n.stl", *nudged));
    auto exact = geo::read_mesh(dir / "n.stl");
    ASSERT_TRUE(exact);
    EXPECT_FALSE(geo::analyze_mesh(*exact).closed);
    geo::MeshReadOptions opt;
    opt.weld_tolerance_mm = 1e-3;
    auto snapped = geo::read_mesh(dir / "n.stl", nullptr, opt);
    ASSERT_TRUE(snapped) << snapped.error().message;
    EXPECT_TRUE(geo::analyze_mesh(*snapped).closed);
}

}  // namespace
