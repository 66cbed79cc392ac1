// Regression tests for what fuzzing the volume readers found (fuzz/README.md): each input is
// rebuilt here from bytes (headers written in the test, or a slice of ours mutated the way the
// fuzzer did), and must get a clear error quickly instead of a huge allocation, a hang or an
// abort inside GDCM.

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>

#include "fixtures/fixtures.h"
#include "geometry/volume/dicom_element_lengths.h"
#include "geometry/volume/dicom_series.h"
#include "geometry/volume/volume_file.h"

namespace crownprep::geo {
namespace {

namespace fs = std::filesystem;
using fixtures::gzip;

void write_file(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

const std::string kHeader =
    "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nendian: little\n"
    "space directions: (0.5,0,0) (0,0.25,0) (0,0,2)\n";

// Found by fuzz_nrrd: "byte skip: 2147483648" on gzip data made the reader allocate (and zero)
// 2 GiB for 24 bytes of samples before inflating a 40-byte stream.
TEST(VolumeFuzzRegression, NrrdGzipByteSkipBeyondWhatTheStreamCanHoldIsRefused) {
    const auto dir = fixtures::temp_dir("fuzz_nrrd_skip");
    write_file(dir / "skip.nrrd", kHeader + "encoding: gzip\nbyte skip: 2147483648\n\n" +
                                      gzip(std::string(24, '\x05')));
    auto v = read_volume_file(dir / "skip.nrrd");
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::Io);
    EXPECT_TRUE(contains(v.error().message, "1032:1")) << v.error().message;
    // The same header without the skip still reads.
    write_file(dir / "ok.nrrd", kHeader + "encoding: gzip\n\n" + gzip(std::string(24, '\x05')));
    auto ok = read_volume_file(dir / "ok.nrrd");
    ASSERT_TRUE(ok) << ok.error().message;
    EXPECT_EQ(ok->at(3, 2, 1), 5);
}

// A skip the stream can hold is decoded and dropped, not stored.
TEST(VolumeFuzzRegression, NrrdGzipByteSkipIsDecodedAndDropped) {
    const auto dir = fixtures::temp_dir("fuzz_nrrd_skip_ok");
    std::string data(100, '\x01');
    data += std::string(24, '\x07');
    write_file(dir / "skip.nrrd", kHeader + "encoding: gzip\nbyte skip: 100\n\n" + gzip(data));
    auto v = read_volume_file(dir / "skip.nrrd");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->at(0, 0, 0), 7);
    EXPECT_EQ(v->at(3, 2, 1), 7);
}

// ASCII data: the values were allocated (8 bytes each) before any was read; 1000^3 asks 8 GB.
TEST(VolumeFuzzRegression, NrrdAsciiSizesTheTextCannotHoldAreRefused) {
    const auto dir = fixtures::temp_dir("fuzz_nrrd_ascii");
    write_file(dir / "a.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1000 1000 1000\nencoding: ascii\n\n"
               "1 2 3 4 5 6 7 8 9 10\n");
    auto v = read_volume_file(dir / "a.nrrd");
    ASSERT_FALSE(v);
    EXPECT_TRUE(contains(v.error().message, "1000000000 ASCII values")) << v.error().message;
}

// A header asking for more voxels than the limit names the limit (2^30 voxels).
TEST(VolumeFuzzRegression, NrrdAndNiftiSizesOverTheVoxelLimitNameTheLimit) {
    const auto dir = fixtures::temp_dir("fuzz_nrrd_limit");
    write_file(dir / "big.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2000 2000 300\nencoding: raw\n\n");
    auto v = read_volume_file(dir / "big.nrrd");
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::InvalidInput);
    EXPECT_TRUE(contains(v.error().message, "limit 2^30")) << v.error().message;

    // NIfTI: 32767^3 int16 voxels.
    unsigned char h[352] = {};
    auto put = [&](std::size_t off, const void* src, std::size_t n) {
        std::memcpy(h + off, src, n);
    };
    const std::int32_t sizeof_hdr = 348;
    put(0, &sizeof_hdr, 4);
    const std::int16_t dim[8] = {3, 32767, 32767, 32767, 1, 1, 1, 1};
    put(40, dim, sizeof dim);
    const std::int16_t datatype = 4, bitpix = 16;
    put(70, &datatype, 2);
    put(72, &bitpix, 2);
    const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    put(76, pixdim, sizeof pixdim);
    const float vox_offset = 352;
    put(108, &vox_offset, 4);
    std::memcpy(h + 344, "n+1", 4);
    write_file(dir / "big.nii", std::string(reinterpret_cast<char*>(h), sizeof h));
    auto n = read_volume_file(dir / "big.nii");
    ASSERT_FALSE(n);
    // validate_grid's own limit speaks first here: "... voxels exceeds the limit of N".
    EXPECT_TRUE(contains(n.error().message, "limit")) << n.error().message;
}

// .nii.gz with a vox_offset near 1e9: the skipped part was allocated and zeroed whole.
TEST(VolumeFuzzRegression, NiftiGzipOffsetBeyondTheStreamIsRefused) {
    const auto dir = fixtures::temp_dir("fuzz_nifti_offset");
    unsigned char h[352] = {};
    const std::int32_t sizeof_hdr = 348;
    std::memcpy(h, &sizeof_hdr, 4);
    const std::int16_t dim[8] = {3, 2, 2, 2, 1, 1, 1, 1};
    std::memcpy(h + 40, dim, sizeof dim);
    const std::int16_t datatype = 2, bitpix = 8;
    std::memcpy(h + 70, &datatype, 2);
    std::memcpy(h + 72, &bitpix, 2);
    const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    std::memcpy(h + 76, pixdim, sizeof pixdim);
    const float vox_offset = 9.0e8f;
    std::memcpy(h + 108, &vox_offset, 4);
    std::memcpy(h + 344, "n+1", 4);
    write_file(dir / "far.nii.gz",
               gzip(std::string(reinterpret_cast<char*>(h), sizeof h) + std::string(8, '\x01')));
    auto v = read_volume_file(dir / "far.nii.gz");
    ASSERT_FALSE(v);
    EXPECT_TRUE(contains(v.error().message, "1032:1")) << v.error().message;
}

// Float data whose every 16th value is NaN: the percentile sample was empty and read past it.
TEST(VolumeFuzzRegression, FloatScalingWithNanAtEverySampledValueUsesTheOthers) {
    const auto dir = fixtures::temp_dir("fuzz_nrrd_nan");
    std::vector<float> values(32, 0.01f);
    values[0] = values[16] = std::numeric_limits<float>::quiet_NaN();
    std::string raw(reinterpret_cast<const char*>(values.data()), values.size() * 4);
    write_file(dir / "nan.nrrd",
               "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 2\n"
               "endian: little\nencoding: raw\n\n" +
                   raw);
    Report report;
    auto v = read_volume_file(dir / "nan.nrrd", &report);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->at(1, 0, 0), 3000);   // 0.01 is the 99.9th percentile: scaled to 3000
    EXPECT_EQ(v->at(0, 0, 0), -1000);  // NaN is air
}

// ---- DICOM: a slice of ours, mutated as the fuzzer did ----

class DicomFuzzRegression : public ::testing::Test {
  protected:
    void SetUp() override {
        dir = fixtures::temp_dir("fuzz_dicom");
        VoxelGrid g;
        g.dims = {4, 3, 1};
        auto v = make_volume(g, 100);
        ASSERT_TRUE(v);
        ASSERT_TRUE(write_dicom_series(dir / "series", *v));
        slice = read_file(dir / "series" / "slice_0001.dcm");
        ASSERT_GT(slice.size(), 300u);
        ASSERT_EQ(slice.compare(128, 4, "DICM"), 0);
    }
    /// Writes `bytes` as one file and reads it the way `crownprep info FILE` does.
    Result<Volume> read_one(const std::string& name, const std::string& bytes) {
        write_file(dir / name, bytes);
        DicomReadOptions o;
        o.threads = 1;
        return read_dicom_series(dir / name, nullptr, o);
    }
    std::size_t pixel_data_at() const {
        const std::string tag("\xE0\x7F\x10\x00OW", 6);
        return slice.rfind(tag);
    }
    fs::path dir;
    std::string slice;
};

TEST_F(DicomFuzzRegression, TheUnmutatedSliceReads) {
    auto v = read_one("ok.dcm", slice);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->at(3, 2, 0), 100);
    EXPECT_TRUE(detail::check_dicom_element_lengths(dir / "ok.dcm", true));
}

// Found by fuzz_dicom: 7 bytes after the pixel data made GDCM's recovery assert (abort).
TEST_F(DicomFuzzRegression, TrailingBytesTooShortForAnElementAreRefused) {
    auto v = read_one("tail.dcm", slice + std::string(7, '\x11'));
    ASSERT_FALSE(v);
    EXPECT_TRUE(contains(v.error().message, "too few for an element header")) << v.error().message;
}

// Pixel data claiming 4 GiB: GDCM allocated and zeroed it before finding the file short.
TEST_F(DicomFuzzRegression, PixelDataLongerThanTheFileIsTruncated) {
    std::string b = slice;
    const std::size_t at = pixel_data_at();
    ASSERT_NE(at, std::string::npos);
    const std::uint32_t huge = 0xFFFFFFF0u;
    std::memcpy(b.data() + at + 8, &huge, 4);  // tag 4, VR 2, reserved 2, then the length
    auto v = read_one("long_pixels.dcm", b);
    ASSERT_FALSE(v);
    EXPECT_TRUE(contains(v.error().message, "before the end of its pixel data"))
        << v.error().message;
    EXPECT_TRUE(contains(v.error().message, "long_pixels.dcm")) << v.error().message;
}

// An element header with a VR that is no VR (the fuzzer's "RT"): GDCM guessed on and read a
// 1.3 GB length from the next bytes.
TEST_F(DicomFuzzRegression, AnInvalidVrIsRefusedNotGuessed) {
    std::string b = slice;
    const std::size_t at = b.find(std::string("\x08\x00\x60\x00", 4));  // (0008,0060) Modality
    ASSERT_NE(at, std::string::npos);
    b[at + 4] = 'R';
    b[at + 5] = 'T';
    write_file(dir / "vr.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "vr.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message,
                         "no valid DICOM element header at byte " + std::to_string(at)))
        << check.error().message;
    auto scan = scan_dicom_folder(dir / "vr.dcm");
    ASSERT_TRUE(scan) << scan.error().message;
    EXPECT_EQ(scan->not_dicom.size(), 1u);
}

// Files that end inside the file meta, or right after the preamble: GDCM asserted.
TEST_F(DicomFuzzRegression, FilesEndingInTheFileMetaAreRefused) {
    for (std::size_t size : {133, 140, 160, 200}) {
        write_file(dir / "short.dcm", slice.substr(0, size));
        auto check = detail::check_dicom_element_lengths(dir / "short.dcm", false);
        EXPECT_FALSE(check) << size;
        auto v = read_one("short.dcm", slice.substr(0, size));
        EXPECT_FALSE(v) << size;
    }
}

// An item or a sequence delimiter where no sequence is open: GDCM's nested reader asserted.
TEST_F(DicomFuzzRegression, ItemTagsOutsideSequencesAreRefused) {
    std::string b = slice;
    const std::size_t at = b.find(std::string("\x08\x00\x60\x00", 4));
    ASSERT_NE(at, std::string::npos);
    // Replace the Modality element (8 + 2 bytes "CT") by an item tag with a 2-byte length.
    const std::string item("\xFE\xFF\x00\xE0\x02\x00\x00\x00", 8);
    b.replace(at, 8, item);
    write_file(dir / "item.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "item.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "not inside a sequence")) << check.error().message;
    const std::string delim("\xFE\xFF\xDD\xE0\x00\x00\x00\x00", 8);
    b = slice;
    b.replace(at, 8, delim);
    write_file(dir / "delim.dcm", b);
    check = detail::check_dicom_element_lengths(dir / "delim.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "closes no open sequence"))
        << check.error().message;
}

// Found by fuzz_dicom (libFuzzer, an out-of-memory at malloc(4278254592)): a sequence delimiter
// closing encapsulated pixel data claimed 0xFF00FC00 bytes; GDCM allocated them.
TEST_F(DicomFuzzRegression, ADelimiterWithALengthIsRefused) {
    std::string b = slice;
    const std::size_t at = b.find(std::string("\x08\x00\x60\x00", 4));
    ASSERT_NE(at, std::string::npos);
    b.replace(at, 8, std::string("\xFE\xFF\xDD\xE0\x00\xFC\x00\xFF", 8));
    write_file(dir / "delim_length.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "delim_length.dcm", true);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "claims 4278254592 bytes (it has none)"))
        << check.error().message;
}

// A slice claiming 65535 x 65535 pixels (4.3e9 voxels, 8.6 GB of HU): refused from the header,
// with the limit, before any pixel is decoded or allocated.
TEST_F(DicomFuzzRegression, AbsurdRowsAndColumnsAreRefusedWithTheVoxelLimit) {
    std::string b = slice;
    for (const char* tag : {"\x28\x00\x10\x00US\x02\x00", "\x28\x00\x11\x00US\x02\x00"}) {
        const std::size_t at = b.find(std::string(tag, 8));
        ASSERT_NE(at, std::string::npos);
        b[at + 8] = '\xFF';
        b[at + 9] = '\xFF';
    }
    auto v = read_one("huge.dcm", b);
    ASSERT_FALSE(v);
    EXPECT_TRUE(contains(v.error().message, "exceeds the limit of 1073741824"))
        << v.error().message;
}

// Found by the replay driver: a bit flip turned (0008,0018) into (0008,0010), the retired
// Recognition Code, whose value GDCM's pixmap reader asserts is "ACR-NEMA" (abort).
TEST_F(DicomFuzzRegression, ARecognitionCodeThatIsNotAcrNemaIsRefused) {
    std::string b = slice;
    const std::size_t at = b.find(std::string("\x08\x00\x18\x00UI", 6));  // SOP Instance UID
    ASSERT_NE(at, std::string::npos);
    b[at + 2] = '\x10';
    auto v = read_one("recognition.dcm", b);
    ASSERT_FALSE(v);
    write_file(dir / "recognition.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "recognition.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "Recognition Code")) << check.error().message;
}

// Found by the replay driver: Samples per Pixel 0xFFFF, or with another VR than US, made GDCM's
// pixmap reader assert (abort).
TEST_F(DicomFuzzRegression, ImagePixelCountsThatAreNotOneUsValueAreRefused) {
    const std::string tag("\x28\x00\x02\x00US\x02\x00", 8);  // (0028,0002) Samples per Pixel
    const std::size_t at = slice.find(tag);
    ASSERT_NE(at, std::string::npos);
    std::string b = slice;
    b[at + 8] = '\xFF';
    b[at + 9] = '\xFF';
    EXPECT_FALSE(read_one("spp.dcm", b));
    write_file(dir / "spp.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "spp.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "Samples per Pixel")) << check.error().message;
    b = slice;
    b[at + 4] = 'C';
    b[at + 5] = 'S';
    EXPECT_FALSE(read_one("spp_vr.dcm", b));
}

// A file meta group length that disagrees with the meta elements: GDCM's recovery asserted.
TEST_F(DicomFuzzRegression, AWrongFileMetaGroupLengthIsRefused) {
    std::string b = slice;
    ASSERT_EQ(b.compare(132, 6, std::string("\x02\x00\x00\x00UL", 6)), 0);
    b[140] = static_cast<char>(b[140] + 16);
    write_file(dir / "meta.dcm", b);
    auto check = detail::check_dicom_element_lengths(dir / "meta.dcm", false);
    ASSERT_FALSE(check);
    EXPECT_TRUE(contains(check.error().message, "group length")) << check.error().message;
}

// Every real DICOM file of ../shared/data that GDCM reads passes the walk (no false refusals);
// the truncated ones get the truncation message.
TEST(DicomElementLengths, RealFilesPassTheWalk) {
    const fs::path root = fixtures::shared_data("pydicom_testfiles");
    if (!fs::exists(root)) GTEST_SKIP() << "shared data not present: " << root;
    for (const char* name :
         {"CT_small.dcm", "MR_small.dcm", "MR_small_bigendian.dcm", "MR_small_implicit.dcm",
          "MR_small_RLE.dcm", "JPEG2000.dcm", "image_dfl.dcm", "UN_sequence.dcm",
          "nested_priv_SQ.dcm", "ExplVR_BigEndNoMeta.dcm", "ExplVR_LitEndNoMeta.dcm",
          "from_pydicom-data/eCT_Supplemental.dcm"}) {
        auto ok = detail::check_dicom_element_lengths(root / name, true);
        EXPECT_TRUE(ok) << name << ": " << ok.error().message;
    }
    auto tr = detail::check_dicom_element_lengths(root / "MR_truncated.dcm", true);
    ASSERT_FALSE(tr);
    EXPECT_TRUE(contains(tr.error().message, "truncated")) << tr.error().message;
}

}  // namespace
}  // namespace crownprep::geo
