// Hostile and broken files, made here with small helpers: each must give a clear error naming the
// file and the reason, or a counted repair in the Report. Never a crash, a hang or a huge alloc.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include "fixtures/fixtures.h"
#include "geometry/core/mesh_info.h"
#include "geometry/io/mesh_io.h"

namespace geo = crownprep::geo;
namespace fs = std::filesystem;
using namespace crownprep::fixtures;

namespace {

fs::path write_file(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

void put_u32(std::string& s, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put_f32(std::string& s, float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    put_u32(s, u);
}

/// Binary STL with the given header text, announced count, and triangles (9 floats each).
std::string binary_stl(const std::string& header, std::uint32_t announced,
                       const std::vector<std::array<float, 9>>& tris) {
    std::string s = header;
    s.resize(80, ' ');
    put_u32(s, announced);
    for (const auto& t : tris) {
        for (int k = 0; k < 3; ++k) put_f32(s, 0.f);
        for (float f : t) put_f32(s, f);
        s += std::string(2, '\0');
    }
    return s;
}

std::vector<std::array<float, 9>> cube_triangles() {
    std::vector<std::array<float, 9>> out;
    const auto soup = geo::to_arrays(cube(1.0));
    for (const auto& t : soup.triangles) {
        std::array<float, 9> a{};
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) a[3 * c + k] = static_cast<float>(soup.positions[t[c]][k]);
        out.push_back(a);
    }
    return out;
}

std::string cube_obj(const std::string& extra_faces = {}, bool flip_first = false) {
    std::string s;
    for (int i = 0; i < 8; ++i)
        s += "v " + std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " +
             std::to_string((i >> 2) & 1) + "\n";
    const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                          {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (int i = 0; i < 12; ++i) {
        const bool flip = flip_first && i == 0;
        s += "f " + std::to_string(f[i][0] + 1) + " " + std::to_string(f[i][flip ? 2 : 1] + 1) +
             " " + std::to_string(f[i][flip ? 1 : 2] + 1) + "\n";
    }
    return s + extra_faces;
}

bool contains(const std::string& haystack, const std::string& needle) {
    return haystack.find(needle) != std::string::npos;
}

bool any_warning(const geo::Report& r, const std::string& needle) {
    for (const auto& w : r.warnings)
        if (contains(w, needle)) return true;
    return false;
}

class BadInput : public ::testing::Test {
  protected:
    fs::path dir_ = temp_dir("badinput");
};

TEST_F(BadInput, MissingFileIsIoAndNamesIt) {
    auto r = geo::read_mesh(dir_ / "nope.stl");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::Io);
    EXPECT_TRUE(contains(r.error().message, "nope.stl"));
}

TEST_F(BadInput, TruncatedBinaryStlSaysHowMany) {
    auto tris = cube_triangles();
    std::string bytes = binary_stl("truncated", 5120, tris);
    const auto p = write_file(dir_ / "trunc.stl", bytes);
    auto r = geo::read_mesh(p);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_TRUE(
        contains(r.error().message, "header says 5120 triangles, file holds 12 (truncated?)"))
        << r.error().message;
    EXPECT_TRUE(contains(r.error().message, "trunc.stl"));
    // Cut in the middle of a facet too.
    const auto p2 =
        write_file(dir_ / "cut.stl", binary_stl("x", 12, tris).substr(0, 84 + 50 * 5 + 17));
    auto r2 = geo::read_mesh(p2);
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "file holds 5")) << r2.error().message;
}

TEST_F(BadInput, TrailingBytesAfterBinaryStlAreAWarning) {
    const auto p = write_file(dir_ / "extra.stl", binary_stl("x", 12, cube_triangles()) + "Z");
    geo::Report report;
    auto r = geo::read_mesh(p, &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->n_faces(), 12u);
    EXPECT_TRUE(any_warning(report, "1 trailing bytes"));
}

TEST_F(BadInput, BinaryStlWhoseHeaderStartsWithSolid) {
    const auto p =
        write_file(dir_ / "solid.stl", binary_stl("solid looks like ascii", 12, cube_triangles()));
    auto r = geo::read_mesh(p);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->n_faces(), 12u);
    EXPECT_TRUE(geo::analyze_mesh(*r).closed);
}

TEST_F(BadInput, NanInBinaryStlNamesTheFacet) {
    auto tris = cube_triangles();
    tris[7][4] = std::nanf("");
    auto r = geo::read_mesh(write_file(dir_ / "nan.stl", binary_stl("x", 12, tris)));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_TRUE(contains(r.error().message, "facet 7")) << r.error().message;
    tris[7][4] = INFINITY;
    auto r2 = geo::read_mesh(write_file(dir_ / "inf.stl", binary_stl("x", 12, tris)));
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "non-finite"));
}

TEST_F(BadInput, NanInTextFormatsNamesTheVertex) {
    auto r = geo::read_mesh(write_file(dir_ / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"));
    ASSERT_FALSE(r);
    EXPECT_TRUE(contains(r.error().message, "vertex 1")) << r.error().message;
    auto r2 = geo::read_mesh(
        write_file(dir_ / "inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n"));
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "vertex 1")) << r2.error().message;
    auto r3 =
        geo::read_mesh(write_file(dir_ / "nan.ply",
                                  "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                  "property float y\nproperty float z\nelement face 1\n"
                                  "property list uchar int vertex_indices\nend_header\n"
                                  "0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n"));
    ASSERT_FALSE(r3);
    EXPECT_TRUE(contains(r3.error().message, "vertex 2")) << r3.error().message;
    auto r4 =
        geo::read_mesh(write_file(dir_ / "nan_ascii.stl",
                                  "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                                  "vertex 1 0 0\nvertex 0 NaN 0\nendloop\nendfacet\nendsolid\n"));
    ASSERT_FALSE(r4);
    EXPECT_TRUE(contains(r4.error().message, "facet 0")) << r4.error().message;
}

TEST_F(BadInput, ZeroFacesIsNoTriangles) {
    for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{
             {"empty.stl", ""},
             {"empty_ascii.stl", "solid e\nendsolid e\n"},
             {"empty_bin.stl", binary_stl("x", 0, {})},
             {"empty.obj", "# nothing\n"},
             {"verts_only.obj", "v 0 0 0\nv 1 0 0\n"},
             {"empty.off", "OFF\n0 0 0\n"},
             {"empty.ply",
              "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
              "property float z\nelement face 0\nproperty list uchar int "
              "vertex_indices\nend_header\n"}}) {
        auto r = geo::read_mesh(write_file(dir_ / name, bytes));
        ASSERT_FALSE(r) << name;
        EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput) << name;
        EXPECT_TRUE(contains(r.error().message, name)) << r.error().message;
        if (name != "empty.stl") {  // 0 bytes: not even a header
            EXPECT_TRUE(contains(r.error().message, "no triangles"))
                << name << ": " << r.error().message;
        }
    }
}

TEST_F(BadInput, GarbageIsRejectedWithAReason) {
    std::string garbage;
    for (int i = 0; i < 3000; ++i) garbage += static_cast<char>((i * 7919) % 251);
    for (const char* name : {"g.stl", "g.ply", "g.obj", "g.off", "g.gltf", "g.glb"}) {
        auto r = geo::read_mesh(write_file(dir_ / name, garbage));
        ASSERT_FALSE(r) << name;
        EXPECT_FALSE(r.error().message.empty());
        EXPECT_TRUE(contains(r.error().message, name)) << r.error().message;
    }
    auto sniffed = geo::mesh_format_for(write_file(dir_ / "noext", "hello world"));
    ASSERT_FALSE(sniffed);
    EXPECT_EQ(sniffed.error().code, geo::ErrorCode::Unsupported);
}

TEST_F(BadInput, DegenerateAndDuplicateFacesAreDroppedAndCounted) {
    // A cube plus one face repeating a vertex and one duplicate (reversed) of face 2.
    geo::Report report;
    auto r = geo::read_mesh(write_file(dir_ / "dup.obj", cube_obj("f 1 1 2\nf 5 7 6\nf 5 6 7\n")),
                            &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->n_faces(), 12u);
    EXPECT_TRUE(any_warning(report, "1 degenerate faces"))
        << ::testing::PrintToString(report.warnings);
    EXPECT_TRUE(any_warning(report, "2 duplicated faces"))
        << ::testing::PrintToString(report.warnings);
    EXPECT_TRUE(geo::analyze_mesh(*r).closed);
}

TEST_F(BadInput, NonManifoldEdgeFacesAreDroppedAndCounted) {
    // A fin: a third triangle on the cube edge 0-1 (vertices 1 and 2 in OBJ numbering).
    std::string obj = cube_obj();
    obj = "v 0.5 -1 -1\n" + obj;  // shift indices: vertex 1 is the fin tip
    std::string shifted;
    for (std::size_t pos = 0; pos < obj.size();) {
        const std::size_t eol = obj.find('\n', pos);
        std::string line = obj.substr(pos, eol - pos);
        pos = eol + 1;
        if (line.rfind("f ", 0) == 0) {
            int a, b, c;
            std::sscanf(line.c_str(), "f %d %d %d", &a, &b, &c);
            line = "f " + std::to_string(a + 1) + " " + std::to_string(b + 1) + " " +
                   std::to_string(c + 1);
        }
        shifted += line + "\n";
    }
    shifted += "f 2 3 1\n";
    geo::Report report;
    auto r = geo::read_mesh(write_file(dir_ / "fin.obj", shifted), &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->n_faces(), 12u);
    EXPECT_TRUE(any_warning(report, "non-manifold")) << ::testing::PrintToString(report.warnings);
}

TEST_F(BadInput, InconsistentOrientationIsRepaired) {
    geo::Report report;
    auto r =
        geo::read_mesh(write_file(dir_ / "flip.obj", cube_obj({}, /*flip_first=*/true)), &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->n_faces(), 12u);
    const auto info = geo::analyze_mesh(*r);
    EXPECT_TRUE(info.closed);
    EXPECT_NEAR(info.volume_mm3.value_or(0), 1.0, 1e-12);
    EXPECT_TRUE(any_warning(report, "1 faces re-oriented"))
        << ::testing::PrintToString(report.warnings);

    // Without the repair, OpenMesh refuses the flipped face.
    geo::MeshReadOptions off;
    off.repair_orientation = false;
    geo::Report report2;
    auto r2 = geo::read_mesh(dir_ / "flip.obj", &report2, off);
    ASSERT_TRUE(r2);
    EXPECT_LT(r2->n_faces(), 12u);
}

TEST_F(BadInput, InsideOutClosedMeshIsFlipped) {
    auto tris = cube_triangles();
    for (auto& t : tris)
        for (int k = 0; k < 3; ++k) std::swap(t[3 + k], t[6 + k]);
    geo::Report report;
    auto r =
        geo::read_mesh(write_file(dir_ / "inside_out.stl", binary_stl("x", 12, tris)), &report);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_NEAR(geo::analyze_mesh(*r).volume_mm3.value_or(0), 1.0, 1e-6);
    EXPECT_TRUE(any_warning(report, "negative volume"))
        << ::testing::PrintToString(report.warnings);
}

TEST_F(BadInput, AbsurdFileSizeIsRefusedBeforeReading) {
    const auto p = write_file(dir_ / "big.stl", binary_stl("x", 12, cube_triangles()));
    geo::MeshReadOptions opt;
    opt.max_file_bytes = 100;
    auto r = geo::read_mesh(p, nullptr, opt);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::Io);
    EXPECT_TRUE(contains(r.error().message, "over the limit")) << r.error().message;
}

TEST_F(BadInput, AbsurdHeaderCountsAreCheckedAgainstTheFileSize) {
    const std::string ply =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
        "property float x\nproperty float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n" +
        std::string(64, '\0');
    auto r = geo::read_mesh(write_file(dir_ / "huge.ply", ply));
    ASSERT_FALSE(r);
    EXPECT_TRUE(contains(r.error().message, "4000000000")) << r.error().message;
    auto r2 = geo::read_mesh(write_file(dir_ / "huge.off", "OFF\n999999999 999999999 0\n0 0 0\n"));
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "999999999")) << r2.error().message;
    // A huge list length inside a face.
    const std::string ply2 =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n";
    auto r3 = geo::read_mesh(write_file(dir_ / "list.ply", ply2));
    ASSERT_FALSE(r3);
    EXPECT_TRUE(contains(r3.error().message, "list length 4000000000")) << r3.error().message;
}

TEST_F(BadInput, IndexOutOfRangeNamesTheFace) {
    auto r = geo::read_mesh(write_file(dir_ / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"));
    ASSERT_FALSE(r);
    EXPECT_TRUE(contains(r.error().message, "face 0")) << r.error().message;
    auto r2 = geo::read_mesh(
        write_file(dir_ / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"));
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "face 0")) << r2.error().message;
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -5\n";
    auto r3 = geo::read_mesh(write_file(dir_ / "neg.ply", ply));
    ASSERT_FALSE(r3);
    EXPECT_TRUE(contains(r3.error().message, "face 0")) << r3.error().message;
}

TEST_F(BadInput, HostileGltfIsAnError) {
    // Accessor larger than its buffer.
    const std::string gltf =
        R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3000000,"type":"VEC3"}],
      "bufferViews":[{"buffer":0,"byteLength":36}],
      "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    auto r = geo::read_mesh(write_file(dir_ / "bad.gltf", gltf));
    ASSERT_FALSE(r);
    EXPECT_TRUE(contains(r.error().message, "bad.gltf"));
    // A node cycle.
    const std::string cyc = R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],
      "nodes":[{"children":[1]},{"children":[0]}]})";
    auto r2 = geo::read_mesh(write_file(dir_ / "cycle.gltf", cyc));
    ASSERT_FALSE(r2);
    // Truncated GLB.
    ASSERT_TRUE(geo::write_mesh(dir_ / "ok.glb", cube()));
    std::ifstream in(dir_ / "ok.glb", std::ios::binary);
    std::string glb(static_cast<std::size_t>(fs::file_size(dir_ / "ok.glb")), '\0');
    in.read(glb.data(), static_cast<std::streamsize>(glb.size()));
    auto r3 = geo::read_mesh(write_file(dir_ / "cut.glb", glb.substr(0, glb.size() / 2)));
    ASSERT_FALSE(r3);
    EXPECT_TRUE(contains(r3.error().message, "cut.glb"));
}

TEST_F(BadInput, TruncatedTextFilesSayWhere) {
    auto r = geo::read_mesh(write_file(dir_ / "short.off",
                                       "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n"
                                       "3 0 1 3\n" +
                                           std::string(0, ' ')));
    ASSERT_TRUE(r) << r.error().message;  // well-formed: control
    auto r2 = geo::read_mesh(write_file(dir_ / "short2.off",
                                        "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n"
                                        "        \n"));
    ASSERT_FALSE(r2);
    EXPECT_TRUE(contains(r2.error().message, "2 of 3 faces")) << r2.error().message;
    const std::string ply =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n" +
        std::string(36, '\0') + "\3" + std::string(4, '\0');
    auto r3 = geo::read_mesh(write_file(dir_ / "short.ply", ply));
    ASSERT_FALSE(r3);
    EXPECT_TRUE(contains(r3.error().message, "list length 3 ")) << r3.error().message;
}

}  // namespace
