#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "fixtures/fixtures.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::geo {
namespace {

namespace fs = std::filesystem;

/// A 4x3x2 int16 ramp: value = 100k + 10j + i.
std::vector<std::int16_t> ramp() {
    std::vector<std::int16_t> v;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 4; ++i)
                v.push_back(static_cast<std::int16_t>(100 * k + 10 * j + i));
    return v;
}

void write_bytes(const fs::path& p, const std::string& header, const void* data,
                 std::size_t bytes) {
    std::ofstream out(p, std::ios::binary);
    out << header;
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

std::string gzip(const void* data, std::size_t bytes) {
    return crownprep::fixtures::gzip(std::string_view(static_cast<const char*>(data), bytes));
}

const std::string kNrrdHeader =
    "NRRD0004\n# a comment\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\n"
    "space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.25,0) (0,0,2)\nspace origin: "
    "(10,20,30)\n";

class VolumeFile : public ::testing::Test {
  protected:
    void SetUp() override { dir = fixtures::temp_dir("volume_file"); }
    fs::path dir;
};

TEST_F(VolumeFile, NrrdRawGzipAndAsciiReadTheSameRampInPlace) {
    const auto values = ramp();
    write_bytes(dir / "raw.nrrd", kNrrdHeader + "encoding: raw\n\n", values.data(),
                values.size() * 2);
    const std::string gz = gzip(values.data(), values.size() * 2);
    write_bytes(dir / "gz.nrrd", kNrrdHeader + "encoding: gzip\n\n", gz.data(), gz.size());
    std::string ascii;
    for (auto v : values) ascii += std::to_string(v) + " ";
    write_bytes(dir / "ascii.nrrd", kNrrdHeader + "encoding: ascii\n\n", ascii.data(),
                ascii.size());
    for (const char* name : {"raw.nrrd", "gz.nrrd", "ascii.nrrd"}) {
        Report report;
        auto v = read_volume_file(dir / name, &report);
        ASSERT_TRUE(v) << name << ": " << v.error().message;
        EXPECT_EQ(v->dims, (std::array<int, 3>{4, 3, 2})) << name;
        EXPECT_EQ(v->at(3, 2, 1), 123) << name;
        EXPECT_TRUE(v->spacing_mm.isApprox(Eigen::Vector3d(0.5, 0.25, 2.0))) << name;
        EXPECT_TRUE(v->voxel_to_patient(Eigen::Vector3d(1, 1, 1))
                        .isApprox(Eigen::Vector3d(10.5, 20.25, 32)))
            << name;
        EXPECT_TRUE(report.empty()) << name;
    }
}

TEST_F(VolumeFile, NrrdBigEndianAndRasSpaceAreConverted) {
    auto values = ramp();
    for (auto& v : values)
        v = static_cast<std::int16_t>((static_cast<std::uint16_t>(v) >> 8) |
                                      (static_cast<std::uint16_t>(v) << 8));
    std::string header = kNrrdHeader;
    header.replace(header.find("little"), 6, "big");
    header.replace(header.find("left-posterior-superior"), 23, "right-anterior-superior");
    write_bytes(dir / "be.nrrd", header + "encoding: raw\n\n", values.data(), values.size() * 2);
    auto v = read_volume_file(dir / "be.nrrd");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->at(2, 1, 1), 112);
    // RAS (10, 20, 30) is LPS (-10, -20, 30); the i axis points to patient left in RAS = -x in LPS.
    EXPECT_TRUE(v->origin_mm.isApprox(Eigen::Vector3d(-10, -20, 30)));
    EXPECT_TRUE(v->direction.col(0).isApprox(Eigen::Vector3d(-1, 0, 0)));
}

TEST_F(VolumeFile, NiftiWithSformQformAndByteSwapReadsInLps) {
    const auto values = ramp();
    for (int variant = 0; variant < 3; ++variant) {  // 0: sform, 1: qform, 2: sform big-endian
        unsigned char h[352] = {};
        const bool swap = variant == 2;
        auto put = [&](std::size_t off, const void* src, std::size_t n) {
            for (std::size_t i = 0; i < n; ++i)
                h[off + i] = static_cast<const unsigned char*>(src)[swap ? n - 1 - i : i];
        };
        auto i32 = [&](std::size_t off, std::int32_t v) { put(off, &v, 4); };
        auto i16 = [&](std::size_t off, std::int16_t v) { put(off, &v, 2); };
        auto f32 = [&](std::size_t off, float v) { put(off, &v, 4); };
        i32(0, 348);
        const std::int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
        for (int i = 0; i < 8; ++i) i16(40 + 2 * i, dim[i]);
        i16(70, 4);   // int16
        i16(72, 16);  // bitpix
        const float pixdim[8] = {1, 0.5f, 0.25f, 2, 1, 1, 1, 1};
        for (int i = 0; i < 8; ++i) f32(76 + 4 * i, pixdim[i]);
        f32(108, 352);
        f32(112, 2.0f);   // scl_slope
        f32(116, -5.0f);  // scl_inter
        if (variant == 1) {
            i16(252, 1);  // qform: identity rotation, offset
            f32(268, 10), f32(272, 20), f32(276, 30);
        } else {
            i16(254, 1);  // sform rows (RAS)
            const float s[12] = {0.5f, 0, 0, 10, 0, 0.25f, 0, 20, 0, 0, 2, 30};
            for (int i = 0; i < 12; ++i) f32(280 + 4 * i, s[i]);
        }
        std::memcpy(h + 344, "n+1", 4);
        std::vector<std::int16_t> data = values;
        if (swap)
            for (auto& v : data)
                v = static_cast<std::int16_t>((static_cast<std::uint16_t>(v) >> 8) |
                                              (static_cast<std::uint16_t>(v) << 8));
        const fs::path p = dir / ("v" + std::to_string(variant) + ".nii");
        write_bytes(p, std::string(reinterpret_cast<char*>(h), 352), data.data(), data.size() * 2);
        auto v = read_volume_file(p);
        ASSERT_TRUE(v) << variant << ": " << v.error().message;
        EXPECT_EQ(v->at(3, 2, 1), 2 * 123 - 5) << variant;
        EXPECT_TRUE(v->spacing_mm.isApprox(Eigen::Vector3d(0.5, 0.25, 2.0))) << variant;
        EXPECT_TRUE(v->origin_mm.isApprox(Eigen::Vector3d(-10, -20, 30))) << variant;
        // Gzipped, the same file reads the same.
        std::ifstream in(p, std::ios::binary);
        const std::string whole((std::istreambuf_iterator<char>(in)), {});
        const std::string gz = gzip(whole.data(), whole.size());
        write_bytes(dir / ("v" + std::to_string(variant) + ".nii.gz"), gz, nullptr, 0);
        auto g = read_volume_file(dir / ("v" + std::to_string(variant) + ".nii.gz"));
        ASSERT_TRUE(g) << g.error().message;
        EXPECT_EQ(g->hu, v->hu);
    }
}

TEST_F(VolumeFile, RealMicroCtAndDentalCbctFilesRead) {
    const fs::path nrrd = fixtures::shared_data("tomopy_tooth/tooth_recon_fbp.nrrd");
    const fs::path nii =
        fixtures::shared_data("dicom2nifti_series/sirona_multiframe/001_ground_truth.nii.gz");
    if (!fs::exists(nrrd) || !fs::exists(nii)) GTEST_SKIP() << "../shared/data not present";
    Report report;
    auto micro = read_volume_file(nrrd, &report);
    ASSERT_TRUE(micro) << micro.error().message;
    EXPECT_EQ(micro->dims, (std::array<int, 3>{640, 640, 2}));
    // Attenuation values (enamel ~0.01) are scaled into the HU-like range, and the log says so.
    ASSERT_EQ(report.warnings.size(), 1u);
    EXPECT_NE(report.warnings[0].find("not Hounsfield"), std::string::npos);
    const auto [lo, hi] = std::minmax_element(micro->hu.begin(), micro->hu.end());
    EXPECT_GT(*hi, 2500);
    EXPECT_LT(*lo, 0);
    auto cbct = read_volume_file(nii);
    ASSERT_TRUE(cbct) << cbct.error().message;
    EXPECT_EQ(cbct->dims, (std::array<int, 3>{512, 512, 8}));
    EXPECT_NEAR(cbct->spacing_mm.x(), 0.16, 1e-6);
    EXPECT_NEAR(cbct->spacing_mm.z(), 0.16, 1e-6);
}

TEST_F(VolumeFile, BadFilesGetClearErrors) {
    const auto values = ramp();
    struct Case {
        std::string name, content, expect;
    };
    const std::string raw(reinterpret_cast<const char*>(values.data()), values.size() * 2);
    std::string nrrd_2d_bad = kNrrdHeader;
    std::vector<Case> cases = {
        {"magic.nrrd", "NOTNRRD\n\n", "magic"},
        {"truncated.nrrd", kNrrdHeader + "encoding: raw\n\n" + raw.substr(0, 10), "truncated"},
        {"bz.nrrd", kNrrdHeader + "encoding: bzip2\n\n" + raw, "encoding 'bzip2'"},
        {"type.nrrd", "NRRD0004\ntype: block\ndimension: 3\nsizes: 4 3 2\n\n" + raw,
         "sample type 'block'"},
        {"sizes.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 -3 2\n\n" + raw, "sizes"},
        {"huge.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 60000 60000 60000\n\n",
         "exceeds the limit"},
        {"dim4.nrrd", "NRRD0004\ntype: short\ndimension: 4\nsizes: 4 3 2 2\n\n" + raw,
         "dimension 4"},
        {"nosizes.nrrd", "NRRD0004\ntype: short\ndimension: 3\n\n" + raw, "'sizes' is missing"},
        {"badgz.nrrd", kNrrdHeader + "encoding: gzip\n\n" + raw, "gzip"},
        {"short.nii", std::string(100, '\0'), "shorter than a NIfTI-1 header"},
        {"garbage.nii", std::string(400, 'x'), "not a NIfTI-1 file"},
    };
    for (const auto& c : cases) {
        write_bytes(dir / c.name, c.content, nullptr, 0);
        auto v = read_volume_file(dir / c.name);
        ASSERT_FALSE(v) << c.name << " was accepted";
        EXPECT_NE(v.error().message.find(c.expect), std::string::npos)
            << c.name << ": " << v.error().message;
        EXPECT_NE(v.error().message.find(c.name), std::string::npos)
            << c.name << ": the message names the file";
    }
    EXPECT_FALSE(read_volume_file(dir / "missing.nii"));
    EXPECT_FALSE(read_volume_file(dir / "magic.txt"));
    EXPECT_TRUE(is_volume_file("a/b/c.NII.GZ"));
    EXPECT_FALSE(is_volume_file("c.stl"));
}

}  // namespace
}  // namespace crownprep::geo
