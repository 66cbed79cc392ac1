// A 10 GB file, as a new user might pass by mistake (a raw dump, a disk image): every reader of
// outside data refuses it quickly, without reading or allocating its size, with the limit (or the
// reason) in the message. The files are sparse: creating one costs no disk space.

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <fstream>

#include "fixtures/fixtures.h"
#include "geometry/evaluate/metrics_json.h"
#include "geometry/io/mesh_io.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::geo {
namespace {

namespace fs = std::filesystem;
constexpr std::uintmax_t kTenGB = std::uintmax_t{10} << 30;

/// A sparse file of 10 GiB starting with `head`; false when the file system cannot make one.
bool make_sparse(const fs::path& p, const std::string& head) {
    {
        std::ofstream out(p, std::ios::binary);
        out << head;
    }
    std::error_code ec;
    fs::resize_file(p, kTenGB, ec);
    struct stat st {};
    if (ec || ::stat(p.c_str(), &st) != 0) return false;
    return static_cast<std::uintmax_t>(st.st_blocks) * 512 < (std::uintmax_t{64} << 20);
}

class HugeFile : public ::testing::Test {
  protected:
    void SetUp() override { dir = fixtures::temp_dir("huge_file"); }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    fs::path file(const std::string& name, const std::string& head = {}) {
        const fs::path p = dir / name;
        if (!make_sparse(p, head)) ADD_FAILURE() << "no sparse file";
        return p;
    }
    fs::path dir;
};

TEST_F(HugeFile, MeshFilesNameTheSizeLimit) {
    if (!make_sparse(dir / "probe", ""))
        GTEST_SKIP() << "the temp file system makes no sparse files";
    for (const char* name :
         {"scan.stl", "scan.ply", "scan.obj", "scan.glb", "scan_without_extension"}) {
        const auto p = file(name, "solid x\n");
        auto m = read_mesh(p);
        ASSERT_FALSE(m) << name;
        EXPECT_EQ(m.error().code, ErrorCode::Io) << name;
        EXPECT_NE(m.error().message.find("over the limit of 4294967296"), std::string::npos)
            << m.error().message;
    }
}

// A binary STL header claiming 2^31 triangles (100 GB of facets) over two real ones: refused by the
// count the file can hold, before anything is allocated for them.
TEST_F(HugeFile, BinaryStlClaiming2To31TrianglesIsRefusedBeforeAllocating) {
    std::string b(80, ' ');
    const std::uint32_t n = 1u << 31;
    b.append(reinterpret_cast<const char*>(&n), 4);
    b.append(100, '\0');  // two zero facets
    {
        std::ofstream out(dir / "claims.stl", std::ios::binary);
        out << b;
    }
    auto m = read_mesh(dir / "claims.stl");
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().code, ErrorCode::InvalidInput);
    EXPECT_NE(m.error().message.find("header says 2147483648 triangles, file holds 2"),
              std::string::npos)
        << m.error().message;
}

TEST_F(HugeFile, VolumeFilesAreRefusedWithoutReadingThem) {
    if (!make_sparse(dir / "probe", ""))
        GTEST_SKIP() << "the temp file system makes no sparse files";
    const auto t0 = std::chrono::steady_clock::now();
    // NUL bytes without a newline: the first header line used to grow through the whole file.
    auto zeros = read_volume_file(file("zeros.nrrd"));
    ASSERT_FALSE(zeros);
    EXPECT_NE(zeros.error().message.find("not a NRRD file"), std::string::npos)
        << zeros.error().message;
    auto endless = read_volume_file(file("endless.nrrd", "NRRD0004\ntype: short\n# "));
    ASSERT_FALSE(endless);
    EXPECT_NE(endless.error().message.find("longer than 64 KiB"), std::string::npos)
        << endless.error().message;
    // A valid header over 10 GB of data: only what the header asks for is read.
    auto small = read_volume_file(file("small.nrrd",
                                       "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                                       "encoding: raw\n\n"));
    ASSERT_TRUE(small) << small.error().message;
    EXPECT_EQ(small->at(3, 2, 1), 0);
    auto nii = read_volume_file(file("zeros.nii"));
    ASSERT_FALSE(nii);
    EXPECT_NE(nii.error().message.find("sizeof_hdr"), std::string::npos) << nii.error().message;
    // DICOM: a file of zeros is no DICOM (it used to walk as a billion empty elements).
    fs::create_directories(dir / "dicom");
    std::error_code ec;
    fs::rename(file("zeros.dcm"), dir / "dicom" / "zeros.dcm", ec);
    ASSERT_FALSE(ec);
    auto scan = scan_dicom_folder(dir / "dicom");
    ASSERT_TRUE(scan) << scan.error().message;
    EXPECT_EQ(scan->not_dicom.size(), 1u);
    EXPECT_FALSE(read_dicom_series(dir / "dicom"));
    // Quickly: nothing above read more than a few kilobytes.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
}

TEST_F(HugeFile, DesignJsonNamesTheSizeLimit) {
    if (!make_sparse(dir / "probe", ""))
        GTEST_SKIP() << "the temp file system makes no sparse files";
    auto d = read_design_json(file("design.json", "{"));
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("over the limit of 256 MiB"), std::string::npos)
        << d.error().message;
    auto dev = read_design_json("/dev/zero");
    ASSERT_FALSE(dev);
    EXPECT_NE(dev.error().message.find("not a regular file"), std::string::npos)
        << dev.error().message;
}

}  // namespace
}  // namespace crownprep::geo
