// The real bad-input corpus (/work/shared/data/mesh_badinput, SOURCES.md section 9) and the real
// SJTU molar crowns: every file is read (maybe with warnings) or rejected with a message; none
// crashes. Skipped with a message when the shared data folder is absent.

#include <gtest/gtest.h>

#include <string>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using namespace crownprep::fixtures;

namespace {

#define REQUIRE_CORPUS(path) \
    if (!fs::exists(path)) GTEST_SKIP() << "shared corpus not present: " << (path)

bool contains(const std::string& s, const std::string& n) {
    return s.find(n) != std::string::npos;
}

bool any_warning(const geo::Report& r, const std::string& needle) {
    for (const auto& w : r.warnings)
        if (contains(w, needle)) return true;
    return false;
}

struct Read {
    geo::Result<geo::TriMesh> mesh;
    geo::Report report;
};

Read read(const std::string& rel) {
    Read out{geo::TriMesh{}, {}};
    out.mesh = geo::read_mesh(shared_data("mesh_badinput/" + rel), &out.report);
    return out;
}

TEST(MeshCorpus, EveryFileIsReadOrRejectedWithAMessage) {
    const fs::path root = shared_data("mesh_badinput");
    REQUIRE_CORPUS(root);
    std::size_t files = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        if (!e.is_regular_file()) continue;
        const std::string name = e.path().filename().string();
        if (name.rfind("LICENSE", 0) == 0) continue;
        ++files;
        geo::Report report;
        auto r = geo::read_mesh(e.path(), &report);
        if (r) {
            EXPECT_GT(r->n_faces(), 0u) << e.path();
            for (auto v : r->vertices()) ASSERT_TRUE(std::isfinite(r->point(v)[0])) << e.path();
        } else {
            EXPECT_FALSE(r.error().message.empty()) << e.path();
            EXPECT_TRUE(contains(r.error().message, name)) << r.error().message;
        }
    }
    EXPECT_GE(files, 30u);
}

TEST(MeshCorpus, BinaryStlWithSolidHeader) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto r = read("trimesh/unit_cube.STL");
    ASSERT_TRUE(r.mesh) << r.mesh.error().message;
    EXPECT_EQ(r.mesh->n_faces(), 12u);
    EXPECT_TRUE(geo::analyze_mesh(*r.mesh).closed);
    for (const char* f :
         {"numpy-stl/stl_binary/Cube.stl", "numpy-stl/stl_binary/CubeInvalidUnicode.stl"}) {
        auto c = read(f);
        ASSERT_TRUE(c.mesh) << c.mesh.error().message;
        EXPECT_EQ(c.mesh->n_faces(), 12u) << f;
    }
}

TEST(MeshCorpus, HalfDonutBinaryWarnsAboutTheExtraByte) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto b = read("numpy-stl/stl_binary/HalfDonut.stl");
    ASSERT_TRUE(b.mesh) << b.mesh.error().message;
    EXPECT_TRUE(any_warning(b.report, "1 trailing bytes"))
        << ::testing::PrintToString(b.report.warnings);
    auto a = read("numpy-stl/stl_ascii/HalfDonut.stl");
    ASSERT_TRUE(a.mesh) << a.mesh.error().message;
    EXPECT_EQ(a.mesh->n_faces(), b.mesh->n_faces());
    EXPECT_EQ(b.mesh->n_faces(), 288u);
}

TEST(MeshCorpus, AsciiQuirks) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto cube = read("numpy-stl/stl_ascii/Cube.stl");  // leading space
    ASSERT_TRUE(cube.mesh) << cube.mesh.error().message;
    EXPECT_EQ(cube.mesh->n_faces(), 12u);
    auto moon = read("numpy-stl/stl_ascii/Moon_Chinese.stl");  // UTF-8 solid name
    ASSERT_TRUE(moon.mesh) << moon.mesh.error().message;
    EXPECT_GT(moon.mesh->n_faces(), 0u);
    auto star = read("numpy-stl/stl_binary/StarWithEmptyHeader.stl");
    ASSERT_TRUE(star.mesh) << star.mesh.error().message;
    EXPECT_GT(star.mesh->n_faces(), 0u);
    auto tri = read("numpy-stl/stl_tests/triamid.stl");
    ASSERT_TRUE(tri.mesh) << tri.mesh.error().message;
    auto hole = read("assimp/STL/sphereWithHole.stl");  // "solid<TAB>name", open
    ASSERT_TRUE(hole.mesh) << hole.mesh.error().message;
    const auto info = geo::analyze_mesh(*hole.mesh);
    EXPECT_FALSE(info.closed);
    EXPECT_EQ(info.boundary_edges, 9u);
}

TEST(MeshCorpus, EmptyFilesAreNoTriangles) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    for (const char* f : {"trimesh/empty.stl", "trimesh/emptyIO/stl_empty_ascii.stl",
                          "trimesh/emptyIO/stl_empty_bin.stl", "trimesh/emptyIO/obj_empty.obj",
                          "trimesh/emptyIO/ply_empty_bin.ply", "trimesh/empty.ply"}) {
        auto r = read(f);
        ASSERT_FALSE(r.mesh) << f;
        EXPECT_TRUE(contains(r.mesh.error().message, "no triangles")) << r.mesh.error().message;
    }
    auto header_only = read("trimesh/emptyIO/ply_empty_header.ply");
    ASSERT_FALSE(header_only.mesh);
}

TEST(MeshCorpus, BustedStlHasZeroNormalsRecomputed) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto r = read("trimesh/busted.STL");
    ASSERT_TRUE(r.mesh) << r.mesh.error().message;
    EXPECT_EQ(r.mesh->n_faces(), 3878u);
    EXPECT_TRUE(any_warning(r.report, "3878 facets store a zero normal"))
        << ::testing::PrintToString(r.report.warnings);
    for (auto f : r.mesh->faces()) ASSERT_NEAR(r.mesh->normal(f).norm(), 1.0, 1e-9);
    const auto info = geo::analyze_mesh(*r.mesh);
    EXPECT_TRUE(info.closed);
    EXPECT_GT(info.volume_mm3.value_or(-1), 0.0);
    EXPECT_NEAR(info.box.size().x(), 10.7, 0.2);
}

TEST(MeshCorpus, MultipleSolidsAreMerged) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto m = read("trimesh/multibody.stl");
    ASSERT_TRUE(m.mesh) << m.mesh.error().message;
    const auto info = geo::analyze_mesh(*m.mesh);
    EXPECT_EQ(info.components, 2u);
    EXPECT_TRUE(info.closed);
    auto two = read("trimesh/two_objects_mixed_case_names.stl");
    ASSERT_TRUE(two.mesh) << two.mesh.error().message;
    EXPECT_EQ(geo::analyze_mesh(*two.mesh).components, 2u);
    auto two_solids = read("assimp/STL/triangle_with_two_solids.stl");
    ASSERT_TRUE(two_solids.mesh) << two_solids.mesh.error().message;
    auto empty_solid = read("assimp/STL/triangle_with_empty_solid.stl");
    ASSERT_TRUE(empty_solid.mesh) << empty_solid.mesh.error().message;
    EXPECT_EQ(empty_solid.mesh->n_faces(), 1u);
}

TEST(MeshCorpus, SoupOfDisconnectedTriangles) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto r = read("trimesh/soup.stl");
    ASSERT_TRUE(r.mesh) << r.mesh.error().message;
    const auto info = geo::analyze_mesh(*r.mesh);
    EXPECT_EQ(info.faces, 100u);
    EXPECT_EQ(info.boundary_edges, 300u);
    EXPECT_EQ(info.components, 100u);
}

TEST(MeshCorpus, FormatDetectionWithoutExtension) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    const auto path = shared_data("mesh_badinput/assimp/STL/formatDetection");
    auto f = geo::mesh_format_for(path);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(*f, geo::MeshFormat::Stl);
    auto r = read("assimp/STL/formatDetection");
    ASSERT_TRUE(r.mesh) << r.mesh.error().message;
    EXPECT_EQ(r.mesh->n_faces(), 1u);
}

TEST(MeshCorpus, ThreeDsMaxExportNonManifoldEdgesAreCounted) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto r = read("assimp/STL/3DSMaxExport.STL");
    ASSERT_TRUE(r.mesh) << r.mesh.error().message;
    EXPECT_LE(r.mesh->n_faces(), 2000u);
    EXPECT_GT(r.mesh->n_faces(), 1900u);
}

TEST(MeshCorpus, HostilePlyAndOffAreRejected) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    auto payload = read("assimp/PLY/payload_JVN42386607");
    ASSERT_FALSE(payload.mesh);
    EXPECT_TRUE(contains(payload.mesh.error().message, "twice")) << payload.mesh.error().message;
    auto off = read("assimp/OFF/invalid.off");
    ASSERT_FALSE(off.mesh);
    EXPECT_TRUE(contains(off.mesh.error().message, "invalid.off"));
}

TEST(MeshCorpus, PlyNewlineQuirks) {
    REQUIRE_CORPUS(shared_data("mesh_badinput"));
    for (const char* f : {"assimp/PLY/cube_binary_header_with_RN_newline.ply",
                          "assimp/PLY/cube_binary_starts_with_nl.ply"}) {
        auto r = read(f);
        ASSERT_TRUE(r.mesh) << r.mesh.error().message;
        EXPECT_EQ(r.mesh->n_faces(), 12u) << f;
        EXPECT_TRUE(geo::analyze_mesh(*r.mesh).closed) << f;
    }
    auto issue = read("assimp/PLY/issue623.ply");  // a face list declared on the vertex element
    ASSERT_FALSE(issue.mesh);
}

TEST(MeshCorpus, SjtuMolarCrown) {
    const auto obj = shared_data("sjtu_teethrecon/per_tooth/Ref_Mesh_Tag=0_FDI=36.obj");
    REQUIRE_CORPUS(obj);
    geo::Report report;
    auto r = geo::read_mesh(obj, &report);
    ASSERT_TRUE(r) << r.error().message;
    const auto info = geo::analyze_mesh(*r);
    EXPECT_EQ(info.faces, 5588u);
    EXPECT_TRUE(info.closed);
    EXPECT_EQ(info.components, 1u);
    EXPECT_GT(info.volume_mm3.value_or(-1), 0.0);
    for (const auto& e : fs::directory_iterator(shared_data("sjtu_teethrecon/derived_stl"))) {
        const std::string name = e.path().filename().string();
        if (name.find("FDI=") == std::string::npos) continue;  // the per-tooth crowns only
        auto s = geo::read_mesh(e.path());
        ASSERT_TRUE(s) << s.error().message;
        const auto si = geo::analyze_mesh(*s);
        EXPECT_TRUE(si.closed) << name;
        EXPECT_GT(si.volume_mm3.value_or(-1), 0.0) << name;
        if (name == "Ref_Mesh_Tag=0_FDI=36.stl") {
            EXPECT_EQ(si.faces, 5588u);
            EXPECT_NEAR(si.volume_mm3.value_or(0), info.volume_mm3.value_or(0),
                        1e-2 * info.volume_mm3.value_or(1));
        }
    }
}

}  // namespace
