#include "geometry/volume/dicom_series.h"

#include "geometry/io/in_flight_writes.h"
#include "geometry/volume/dicom_element_lengths.h"

// [SECTION] small helpers (strings, numbers, UIDs)
// [SECTION] writing
// [SECTION] header scan
// [SECTION] series geometry (ordering, spacing checks)
// [SECTION] pixel decoding

#include <gdcmByteValue.h>
#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmFileMetaInformation.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmItem.h>
#include <gdcmPixelFormat.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDGenerator.h>
#include <gdcmVR.h>
#include <gdcmWriter.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <fstream>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <vector>

#include <unistd.h>

namespace crownprep::geo {
namespace fs = std::filesystem;

namespace {

// =====================================================================================
// [SECTION] small helpers (strings, numbers, UIDs)
// =====================================================================================

constexpr const char* kCtImageStorage = "1.2.840.10008.5.1.4.1.1.2";

void quiet_gdcm() {
    // GDCM prints to stderr on every odd file; we turn its status into Error messages instead.
    static std::once_flag once;
    std::call_once(once, [] {
        gdcm::Trace::SetDebug(false);
        gdcm::Trace::SetWarning(false);
        gdcm::Trace::SetError(false);
    });
}

std::string trim(std::string s) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0' || s.back() == '\t' ||
                          s.back() == '\r' || s.back() == '\n'))
        s.pop_back();
    std::size_t b = 0;
    while (b < s.size() && (s[b] == ' ' || s[b] == '\0')) ++b;
    return s.substr(b);
}

/// Parses a backslash-separated list of decimal numbers (DS / IS). nullopt on any garbage.
std::optional<std::vector<double>> parse_numbers(const std::string& text) {
    std::vector<double> out;
    std::string s = trim(text);
    if (s.empty()) return std::nullopt;
    std::size_t start = 0;
    while (start <= s.size()) {
        std::size_t end = s.find('\\', start);
        if (end == std::string::npos) end = s.size();
        const std::string item = trim(s.substr(start, end - start));
        if (item.empty()) return std::nullopt;
        char* stop = nullptr;
        const double v = std::strtod(item.c_str(), &stop);
        if (stop == item.c_str() || *stop != '\0' || !std::isfinite(v)) return std::nullopt;
        out.push_back(v);
        start = end + 1;
    }
    return out;
}

std::string fmt(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return buf;
}
std::string fmt(const Eigen::Vector3d& p) {
    return "(" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) + ")";
}

/// Decimal string of at most 16 characters (DICOM DS), as precise as fits.
std::string format_ds(double v) {
    if (v == 0 || std::abs(v) < 1e-300) return "0";
    char buf[64];
    for (int prec = 15; prec >= 1; --prec) {
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strlen(buf) <= 16) return buf;
    }
    return "0";
}

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/// "2.25." + a 128-bit number hashed from (seed, purpose, index): a valid UUID-derived UID.
std::string derived_uid(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index) {
    const std::uint64_t hi = splitmix64(seed ^ splitmix64(purpose * 0x100000001B3ull + index));
    const std::uint64_t lo = splitmix64(hi ^ 0xD1B54A32D192ED03ull ^ index);
    __extension__ typedef unsigned __int128 U128;
    U128 v = (U128(hi | 1ull << 63) << 64) | U128(lo);
    std::string digits;
    while (v > 0) {
        digits.push_back(char('0' + int(v % 10)));
        v /= 10;
    }
    std::reverse(digits.begin(), digits.end());
    return "2.25." + digits;
}

std::string fresh_uid() {
    gdcm::UIDGenerator gen;
    const char* uid = gen.Generate();
    return uid ? std::string(uid) : std::string();
}

// =====================================================================================
// [SECTION] writing
// =====================================================================================

void put(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, const gdcm::VR& vr,
         std::string value) {
    if (value.size() % 2) value.push_back(vr == gdcm::VR::UI ? '\0' : ' ');
    gdcm::DataElement de(gdcm::Tag(group, element));
    de.SetVR(vr);
    de.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
    ds.Replace(de);
}

void put_us(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, std::uint16_t value) {
    const char bytes[2] = {char(value & 0xff),
                           char(value >> 8)};  // little endian whatever the host
    gdcm::DataElement de(gdcm::Tag(group, element));
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(bytes, 2);
    ds.Replace(de);
}

struct SeriesUids {
    std::string study, series, frame_of_reference;
};

Result<void> write_slice(const fs::path& file, const Volume& v, int k, const SeriesUids& uids,
                         const std::string& sop_uid, const DicomWriteOptions& o) {
    gdcm::Writer writer;
    gdcm::File& f = writer.GetFile();
    gdcm::DataSet& ds = f.GetDataSet();
    const int cols = v.dims[0], rows = v.dims[1];
    const Eigen::Vector3d ipp = v.voxel_to_patient(Eigen::Vector3d(0, 0, k));
    const Eigen::Vector3d r = v.direction.col(0), c = v.direction.col(1);
    const Eigen::Vector3d n = r.cross(c);

    put(ds, 0x0008, 0x0008, gdcm::VR::CS, "DERIVED\\SECONDARY\\AXIAL");
    put(ds, 0x0008, 0x0016, gdcm::VR::UI, kCtImageStorage);
    put(ds, 0x0008, 0x0018, gdcm::VR::UI, sop_uid);
    put(ds, 0x0008, 0x0020, gdcm::VR::DA, o.study_date);
    put(ds, 0x0008, 0x0021, gdcm::VR::DA, o.study_date);
    put(ds, 0x0008, 0x0030, gdcm::VR::TM, "120000");
    put(ds, 0x0008, 0x0050, gdcm::VR::SH, "");
    put(ds, 0x0008, 0x0060, gdcm::VR::CS, "CT");
    put(ds, 0x0008, 0x0070, gdcm::VR::LO, "crownprep");
    put(ds, 0x0008, 0x0090, gdcm::VR::PN, "");
    put(ds, 0x0008, 0x1030, gdcm::VR::LO, o.study_description);
    put(ds, 0x0008, 0x103E, gdcm::VR::LO, o.series_description);
    put(ds, 0x0010, 0x0010, gdcm::VR::PN, o.patient_name);
    put(ds, 0x0010, 0x0020, gdcm::VR::LO, o.patient_id);
    put(ds, 0x0010, 0x0030, gdcm::VR::DA, "");
    put(ds, 0x0010, 0x0040, gdcm::VR::CS, "");
    put(ds, 0x0018, 0x0050, gdcm::VR::DS, format_ds(v.spacing_mm.z()));
    put(ds, 0x0018, 0x0088, gdcm::VR::DS, format_ds(v.spacing_mm.z()));
    put(ds, 0x0020, 0x000D, gdcm::VR::UI, uids.study);
    put(ds, 0x0020, 0x000E, gdcm::VR::UI, uids.series);
    put(ds, 0x0020, 0x0010, gdcm::VR::SH, "1");
    put(ds, 0x0020, 0x0011, gdcm::VR::IS, "1");
    put(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(k + 1));
    put(ds, 0x0020, 0x0032, gdcm::VR::DS,
        format_ds(ipp.x()) + "\\" + format_ds(ipp.y()) + "\\" + format_ds(ipp.z()));
    put(ds, 0x0020, 0x0037, gdcm::VR::DS,
        format_ds(r.x()) + "\\" + format_ds(r.y()) + "\\" + format_ds(r.z()) + "\\" +
            format_ds(c.x()) + "\\" + format_ds(c.y()) + "\\" + format_ds(c.z()));
    put(ds, 0x0020, 0x0052, gdcm::VR::UI, uids.frame_of_reference);
    put(ds, 0x0020, 0x1040, gdcm::VR::LO, "");
    put(ds, 0x0020, 0x1041, gdcm::VR::DS, format_ds(n.dot(ipp)));
    put_us(ds, 0x0028, 0x0002, 1);
    put(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    put_us(ds, 0x0028, 0x0010, static_cast<std::uint16_t>(rows));
    put_us(ds, 0x0028, 0x0011, static_cast<std::uint16_t>(cols));
    put(ds, 0x0028, 0x0030, gdcm::VR::DS,
        format_ds(v.spacing_mm.y()) + "\\" + format_ds(v.spacing_mm.x()));
    put_us(ds, 0x0028, 0x0100, 16);
    put_us(ds, 0x0028, 0x0101, 16);
    put_us(ds, 0x0028, 0x0102, 15);
    put_us(ds, 0x0028, 0x0103, 1);  // signed: stored value = HU
    put(ds, 0x0028, 0x1050, gdcm::VR::DS, "500");
    put(ds, 0x0028, 0x1051, gdcm::VR::DS, "3000");
    put(ds, 0x0028, 0x1052, gdcm::VR::DS, "0");
    put(ds, 0x0028, 0x1053, gdcm::VR::DS, "1");
    put(ds, 0x0028, 0x1054, gdcm::VR::LO, "HU");

    const std::size_t slice = std::size_t(cols) * std::size_t(rows);
    std::vector<char> pixels(slice * 2);
    const std::int16_t* src = v.hu.data() + slice * std::size_t(k);
    for (std::size_t t = 0; t < slice; ++t) {
        const auto u = static_cast<std::uint16_t>(src[t]);
        pixels[2 * t] = char(u & 0xff);
        pixels[2 * t + 1] = char(u >> 8);
    }
    gdcm::DataElement pd(gdcm::Tag(0x7FE0, 0x0010));
    pd.SetVR(gdcm::VR::OW);
    pd.SetByteValue(pixels.data(), static_cast<std::uint32_t>(pixels.size()));
    ds.Replace(pd);

    f.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    writer.SetFileName(file.c_str());
    if (!writer.Write())
        return Error{ErrorCode::Io, "cannot write DICOM file '" + file.string() + "' (disk full?)"};
    return {};
}

fs::path sibling(const fs::path& dir, const std::string& what) {
    static std::atomic<unsigned> counter{0};
    fs::path p = dir;
    p += "." + what + "." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    return p;
}

}  // namespace

Result<void> write_dicom_series(const fs::path& dir_in, const Volume& volume,
                                const DicomWriteOptions& options, const Progress& progress) {
    quiet_gdcm();
    if (auto ok = validate_volume(volume); !ok) return ok;
    if (volume.dims[0] > 65535 || volume.dims[1] > 65535)
        return Error{ErrorCode::InvalidInput, "slice of " + std::to_string(volume.dims[0]) + "x" +
                                                  std::to_string(volume.dims[1]) +
                                                  " pixels is larger than DICOM allows (65535)"};
    const Eigen::Vector3d r = volume.direction.col(0), c = volume.direction.col(1);
    if (std::abs(r.dot(c)) > 1e-4)
        return Error{
            ErrorCode::InvalidInput,
            "direction columns 0 and 1 are not orthogonal (dot " + format_ds(r.dot(c)) +
                "): DICOM ImageOrientationPatient needs orthonormal row and column directions"};
    if (std::abs(r.cross(c).normalized().dot(volume.direction.col(2))) < 0.99)
        return Error{
            ErrorCode::InvalidInput,
            "direction column 2 is not along the slice normal: a sheared stack cannot be written "
            "as a plain DICOM series; resample first"};

    fs::path dir = dir_in.lexically_normal();
    if (!dir.has_filename()) dir = dir.parent_path();
    if (dir.empty()) return Error{ErrorCode::InvalidInput, "empty output folder name"};
    const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(parent, ec))
        return Error{ErrorCode::Io, "cannot write DICOM series '" + dir.string() + "': folder '" +
                                        parent.string() + "' does not exist"};
    const bool exists = fs::exists(dir, ec);
    if (exists) {
        if (!fs::is_directory(dir, ec))
            return Error{ErrorCode::InvalidInput,
                         "'" + dir.string() + "' exists and is not a folder"};
        if (!fs::is_empty(dir, ec) && !options.overwrite)
            return Error{ErrorCode::InvalidInput,
                         "folder '" + dir.string() +
                             "' exists and is not empty; choose another or allow overwrite"};
    }

    SeriesUids uids;
    const bool seeded = options.uid_seed != 0;
    uids.study = seeded ? derived_uid(options.uid_seed, 1, 0) : fresh_uid();
    uids.series = seeded ? derived_uid(options.uid_seed, 2, 0) : fresh_uid();
    uids.frame_of_reference = seeded ? derived_uid(options.uid_seed, 3, 0) : fresh_uid();
    if (uids.study.empty() || uids.series.empty() || uids.frame_of_reference.empty())
        return Error{ErrorCode::Internal, "GDCM could not generate a UID"};

    const fs::path tmp = sibling(dir, "tmp");
    const InFlightPath in_flight(tmp);
    fs::create_directory(tmp, ec);
    if (ec)
        return Error{ErrorCode::Io,
                     "cannot create temporary folder '" + tmp.string() + "': " + ec.message()};
    auto fail = [&](Error e) -> Result<void> {
        std::error_code ignore;
        fs::remove_all(tmp, ignore);
        return e;
    };

    const int nz = volume.dims[2];
    const int width = std::max(4, int(std::to_string(nz).size()));
    for (int k = 0; k < nz; ++k) {
        if (progress.cancelled())
            return fail(Error{ErrorCode::Cancelled, "DICOM export cancelled"});
        char name[64];
        std::snprintf(name, sizeof name, "slice_%0*d.dcm", std::min(width, 12), k + 1);
        const std::string sop =
            seeded ? derived_uid(options.uid_seed, 4, std::uint64_t(k)) : fresh_uid();
        Result<void> ok;
        try {
            ok = write_slice(tmp / name, volume, k, uids, sop, options);
        } catch (const std::exception& e) {
            ok = Error{ErrorCode::Io,
                       std::string("GDCM failed writing '") + name + "': " + e.what()};
        }
        if (!ok) return fail(ok.error());
        progress.report(double(k + 1) / nz, "writing DICOM");
    }
    if (progress.cancelled()) return fail(Error{ErrorCode::Cancelled, "DICOM export cancelled"});

    const auto placing = lock_placement();  // no stop between the renames
    if (!exists) {
        fs::rename(tmp, dir, ec);
        if (ec)
            return fail(Error{ErrorCode::Io, "cannot rename '" + tmp.string() + "' to '" +
                                                 dir.string() + "': " + ec.message()});
        return {};
    }
    // Replace: move the old folder aside, move the new one in, then delete the old one.
    const fs::path old = sibling(dir, "old");
    fs::rename(dir, old, ec);
    if (ec)
        return fail(
            Error{ErrorCode::Io, "cannot move old '" + dir.string() + "' aside: " + ec.message()});
    fs::rename(tmp, dir, ec);
    if (ec) {
        std::error_code ec2;
        fs::rename(old, dir, ec2);  // put the old one back
        return fail(Error{ErrorCode::Io, "cannot rename '" + tmp.string() + "' to '" +
                                             dir.string() + "': " + ec.message()});
    }
    fs::remove_all(old, ec);
    return {};
}

namespace {

/// Worker threads for `options.threads` (0: all hardware threads) and `n` work items.
int worker_count(int requested, std::size_t n) {
    const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
    const int t = requested > 0 ? requested : hw;
    return int(std::clamp<std::size_t>(std::size_t(t), 1, std::max<std::size_t>(n, 1)));
}

/// Runs `work(i, worker)` for i in [0, n) on `threads` threads (the calling thread is worker 0),
/// handing out the indices in increasing order. `work` returns false for a failure at i; indices
/// above the lowest failure so far are then skipped, but every index below it still runs, so the
/// lowest failing index (returned; n when none failed) does not depend on the thread count.
template <class Work>
std::size_t run_in_order(std::size_t n, int threads, Work&& work) {
    std::atomic<std::size_t> next{0}, first_failure{n};
    auto loop = [&](int worker) {
        for (std::size_t i; (i = next.fetch_add(1)) < n;) {
            if (i > first_failure.load()) continue;
            if (work(i, worker)) continue;
            std::size_t seen = first_failure.load();
            while (i < seen && !first_failure.compare_exchange_weak(seen, i)) {
            }
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(loop, t);
    loop(0);
    for (auto& th : pool) th.join();
    return first_failure.load();
}

// =====================================================================================
// [SECTION] header scan
// =====================================================================================

struct FileHeader {
    fs::path path;
    std::string series_uid, modality, description;
    int rows = 0, cols = 0, frames = 1;
    std::optional<Eigen::Vector3d> ipp;
    std::optional<std::array<double, 6>> iop;
    std::optional<Eigen::Vector2d> pixel_spacing;  ///< (row spacing, column spacing)
    std::optional<double> slice_thickness, spacing_between;
    std::vector<std::optional<Eigen::Vector3d>>
        frame_positions;           ///< per frame (enhanced multi-frame)
    std::uintmax_t file_size = 0;  ///< 0 when unknown
};

std::string raw_string(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
    if (!ds.FindDataElement(tag)) return {};
    const gdcm::DataElement& de = ds.GetDataElement(tag);
    const gdcm::ByteValue* bv = de.GetByteValue();
    if (!bv || !bv->GetPointer()) return {};
    return trim(std::string(bv->GetPointer(), bv->GetLength()));
}

/// The first item of sequence `tag` in `ds`. Holds the sequence alive: GDCM may parse it on the
/// fly (VR UN), and then the SmartPointer is its only owner.
struct FirstItem {
    gdcm::SmartPointer<gdcm::SequenceOfItems> sq;
    const gdcm::DataSet* ds = nullptr;
    explicit operator bool() const { return ds != nullptr; }
};

FirstItem first_item(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
    FirstItem out;
    if (!ds.FindDataElement(tag)) return out;
    out.sq = ds.GetDataElement(tag).GetValueAsSQ();
    if (!out.sq || out.sq->GetNumberOfItems() == 0) return out;
    out.ds = &out.sq->GetItem(1).GetNestedDataSet();
    return out;
}

template <int N>
std::optional<std::array<double, N>> numbers_n(const std::string& s) {
    auto v = parse_numbers(s);
    if (!v || v->size() < std::size_t(N)) return std::nullopt;
    std::array<double, N> a{};
    for (int t = 0; t < N; ++t) a[t] = (*v)[t];
    return a;
}

std::optional<double> number1(const std::string& s) {
    auto v = parse_numbers(s);
    if (!v || v->empty()) return std::nullopt;
    return (*v)[0];
}

std::optional<Eigen::Vector3d> vec3(const std::string& s) {
    auto a = numbers_n<3>(s);
    if (!a) return std::nullopt;
    return Eigen::Vector3d((*a)[0], (*a)[1], (*a)[2]);
}

/// Reads the header of one file (up to the pixel data). nullopt when GDCM cannot parse it.
/// Sets `is_image` when it has Rows and Columns.
std::optional<FileHeader> read_header(const fs::path& path, bool& is_image) {
    is_image = false;
    // GDCM would allocate whatever an element claims before noticing the file is shorter.
    if (!detail::check_dicom_element_lengths(path, /*through_pixel_data=*/false))
        return std::nullopt;
    gdcm::Reader reader;
    reader.SetFileName(path.c_str());
    // Up to the pixel data, without reading its value (GDCM otherwise reads it whole: the scan
    // then costs as much as decoding).
    const gdcm::Tag pixel_data(0x7FE0, 0x0010);
    if (!reader.ReadUpToTag(pixel_data, {pixel_data})) return std::nullopt;
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    if (ds.IsEmpty()) return std::nullopt;
    gdcm::StringFilter sf;
    sf.SetFile(reader.GetFile());
    auto str = [&](std::uint16_t g, std::uint16_t e) {
        const gdcm::Tag t(g, e);
        if (!ds.FindDataElement(t)) return std::string();
        return trim(sf.ToString(t));
    };
    FileHeader h;
    h.path = path;
    h.series_uid = str(0x0020, 0x000E);
    h.modality = str(0x0008, 0x0060);
    h.description = str(0x0008, 0x103E);
    const auto rows = number1(str(0x0028, 0x0010));
    const auto cols = number1(str(0x0028, 0x0011));
    if (!rows || !cols || *rows < 1 || *cols < 1 || *rows > 65535 || *cols > 65535) return h;
    is_image = true;
    h.rows = int(*rows);
    h.cols = int(*cols);
    std::error_code ec;
    h.file_size = fs::file_size(path, ec);
    if (auto nf = number1(str(0x0028, 0x0008))) h.frames = (*nf >= 1 && *nf < 1e7) ? int(*nf) : -1;
    h.ipp = vec3(str(0x0020, 0x0032));
    h.iop = numbers_n<6>(str(0x0020, 0x0037));
    if (auto ps = numbers_n<2>(str(0x0028, 0x0030)))
        h.pixel_spacing = Eigen::Vector2d((*ps)[0], (*ps)[1]);
    else if (auto ips = numbers_n<2>(str(0x0018, 0x1164)))
        h.pixel_spacing = Eigen::Vector2d((*ips)[0], (*ips)[1]);
    h.slice_thickness = number1(str(0x0018, 0x0050));
    h.spacing_between = number1(str(0x0018, 0x0088));

    // Enhanced multi-frame: shared and per-frame functional groups.
    const gdcm::Tag kShared(0x5200, 0x9229), kPerFrame(0x5200, 0x9230);
    const gdcm::Tag kPlanePos(0x0020, 0x9113), kPlaneOri(0x0020, 0x9116),
        kPixelMeasures(0x0028, 0x9110);
    auto apply_groups = [&](const gdcm::DataSet& group) {
        if (FirstItem ori = first_item(group, kPlaneOri))
            if (auto iop = numbers_n<6>(raw_string(*ori.ds, gdcm::Tag(0x0020, 0x0037))))
                h.iop = iop;
        if (FirstItem pm = first_item(group, kPixelMeasures)) {
            if (auto ps = numbers_n<2>(raw_string(*pm.ds, gdcm::Tag(0x0028, 0x0030))))
                h.pixel_spacing = Eigen::Vector2d((*ps)[0], (*ps)[1]);
            if (auto st = number1(raw_string(*pm.ds, gdcm::Tag(0x0018, 0x0050))))
                h.slice_thickness = st;
            if (auto sb = number1(raw_string(*pm.ds, gdcm::Tag(0x0018, 0x0088))))
                h.spacing_between = sb;
        }
    };
    if (FirstItem shared = first_item(ds, kShared)) apply_groups(*shared.ds);
    if (h.frames > 1 && ds.FindDataElement(kPerFrame)) {
        gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(kPerFrame).GetValueAsSQ();
        if (sq && sq->GetNumberOfItems() == std::size_t(h.frames)) {
            if (!h.iop || !h.pixel_spacing) apply_groups(sq->GetItem(1).GetNestedDataSet());
            h.frame_positions.resize(std::size_t(h.frames));
            for (int f = 0; f < h.frames; ++f) {
                const gdcm::DataSet& item = sq->GetItem(std::size_t(f) + 1).GetNestedDataSet();
                if (FirstItem pos = first_item(item, kPlanePos))
                    h.frame_positions[std::size_t(f)] =
                        vec3(raw_string(*pos.ds, gdcm::Tag(0x0020, 0x0032)));
            }
        }
    }
    return h;
}

std::string name_of(const fs::path& p) {
    return "'" + p.filename().string() + "'";
}

struct ScanResult {
    DicomFolderScan scan;
    std::map<std::string, std::vector<FileHeader>> by_series;
};

Result<ScanResult> scan_folder(const fs::path& dir, const DicomReadOptions& options,
                               const Progress& progress) {
    quiet_gdcm();
    std::error_code ec;
    std::vector<fs::path> files;
    // One file (a multi-frame Enhanced CT, a single slice) is a series of its own.
    const bool one_file = fs::is_regular_file(dir, ec);
    if (!one_file && !fs::is_directory(dir, ec))
        return Error{ErrorCode::Io, "'" + dir.string() +
                                        "' is neither a DICOM file nor a folder (pass the file or "
                                        "the folder holding the series)"};
    auto collect = [&](auto&& it) -> Result<void> {
        for (std::remove_reference_t<decltype(it)> end; it != end; it.increment(ec)) {
            if (ec)
                return Error{ErrorCode::Io, "cannot list '" + dir.string() + "': " + ec.message()};
            std::error_code ec2;
            if (it->is_regular_file(ec2)) files.push_back(it->path());
        }
        return {};
    };
    Result<void> listed;
    if (one_file) {
        files.push_back(dir);
    } else if (options.recursive) {
        fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
        if (ec) return Error{ErrorCode::Io, "cannot list '" + dir.string() + "': " + ec.message()};
        listed = collect(it);
    } else {
        fs::directory_iterator it(dir, ec);
        if (ec) return Error{ErrorCode::Io, "cannot list '" + dir.string() + "': " + ec.message()};
        listed = collect(it);
    }
    if (!listed) return listed.error();
    std::sort(files.begin(), files.end());

    // Headers are read in parallel into per-file slots, then sorted out in file order.
    struct Slot {
        std::optional<FileHeader> header;
        bool is_image = false;
    };
    std::vector<Slot> slots(files.size());
    std::atomic<std::size_t> done{0};
    const int threads = worker_count(options.threads, files.size());
    const std::size_t stopped_at =
        run_in_order(files.size(), threads, [&](std::size_t n, int worker) {
            if (progress.cancelled()) return false;
            try {
                slots[n].header = read_header(files[n], slots[n].is_image);
            } catch (...) {
                slots[n].header.reset();
            }
            const std::size_t finished = done.fetch_add(1) + 1;
            if (worker == 0)
                progress.report(0.3 * double(finished) / double(files.size()),
                                "scanning DICOM headers");
            return true;
        });
    if (stopped_at < files.size()) return Error{ErrorCode::Cancelled, "DICOM import cancelled"};
    ScanResult out;
    for (std::size_t n = 0; n < files.size(); ++n) {
        if (!slots[n].header)
            out.scan.not_dicom.push_back(files[n]);
        else if (!slots[n].is_image)
            out.scan.not_image.push_back(files[n]);
        else
            out.by_series[slots[n].header->series_uid].push_back(std::move(*slots[n].header));
    }
    for (const auto& [uid, list] : out.by_series) {
        DicomSeriesSummary s;
        s.series_uid = uid;
        s.modality = list.front().modality;
        s.description = list.front().description;
        s.num_files = list.size();
        for (const auto& h : list) s.num_frames += std::size_t(std::max(h.frames, 0));
        s.rows = list.front().rows;
        s.columns = list.front().cols;
        out.scan.series.push_back(s);
    }
    std::stable_sort(out.scan.series.begin(), out.scan.series.end(),
                     [](const auto& a, const auto& b) { return a.num_frames > b.num_frames; });
    return out;
}

// =====================================================================================
// [SECTION] series geometry (ordering, spacing checks)
// =====================================================================================

struct FrameRef {
    std::size_t file = 0;  ///< index into the series' header list
    int frame = 0;         ///< frame inside that file
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    double d = 0;  ///< position · normal
};

struct SeriesLayout {
    Volume geometry;               ///< dims, spacing, origin, direction (no samples)
    std::vector<FrameRef> frames;  ///< in k order
};

Result<SeriesLayout> layout_series(const std::vector<FileHeader>& files,
                                   const DicomReadOptions& options, Report& report) {
    const FileHeader& first = files.front();
    std::size_t total_frames = 0;
    for (const auto& h : files) {
        if (h.frames < 1)
            return Error{ErrorCode::InvalidInput,
                         name_of(h.path) + ": NumberOfFrames is not a sane positive number"};
        if (h.rows != first.rows || h.cols != first.cols)
            return Error{ErrorCode::InvalidInput,
                         "slices differ in size: " + name_of(first.path) + " is " +
                             std::to_string(first.cols) + "x" + std::to_string(first.rows) + ", " +
                             name_of(h.path) + " is " + std::to_string(h.cols) + "x" +
                             std::to_string(h.rows)};
        total_frames += std::size_t(h.frames);
    }
    if (files.size() > 1)
        for (const auto& h : files)
            if (h.frames > 1)
                return Error{ErrorCode::Unsupported, "series mixes a multi-frame file (" +
                                                         name_of(h.path) +
                                                         ") with other files; load it on its own"};
    const std::size_t voxels = std::size_t(first.rows) * std::size_t(first.cols) * total_frames;
    if (voxels > options.max_voxels)
        return Error{ErrorCode::InvalidInput,
                     "series of " + std::to_string(first.cols) + "x" + std::to_string(first.rows) +
                         "x" + std::to_string(total_frames) + " voxels exceeds the limit of " +
                         std::to_string(options.max_voxels)};

    // Orientation and pixel spacing: the same in every file.
    std::array<double, 6> iop{1, 0, 0, 0, 1, 0};
    if (first.iop)
        iop = *first.iop;
    else
        report.warn(name_of(first.path) +
                    ": no ImageOrientationPatient; assuming axial (identity)");
    Eigen::Vector2d ps(1, 1);
    if (first.pixel_spacing)
        ps = *first.pixel_spacing;
    else
        report.warn(name_of(first.path) + ": no PixelSpacing; assuming 1 mm pixels");
    if (!(ps.x() > 0) || !(ps.y() > 0))
        return Error{ErrorCode::InvalidInput, name_of(first.path) + ": PixelSpacing " +
                                                  fmt(ps.x()) + "\\" + fmt(ps.y()) +
                                                  " is not positive"};
    for (const auto& h : files) {
        if (h.iop.has_value() != first.iop.has_value())
            return Error{ErrorCode::InvalidInput,
                         name_of(h.path) + " and " + name_of(first.path) +
                             " disagree on ImageOrientationPatient (one lacks it)"};
        if (h.iop)
            for (int t = 0; t < 6; ++t)
                if (std::abs((*h.iop)[t] - iop[t]) > 1e-4)
                    return Error{ErrorCode::InvalidInput,
                                 "slices have different orientations: " + name_of(h.path) + " vs " +
                                     name_of(first.path) +
                                     " (ImageOrientationPatient differs); one series "
                                     "must have one orientation"};
        const Eigen::Vector2d hps = h.pixel_spacing.value_or(Eigen::Vector2d(1, 1));
        if ((hps - ps).cwiseAbs().maxCoeff() > 1e-4 * std::max(1.0, ps.maxCoeff()))
            return Error{ErrorCode::InvalidInput,
                         "slices have different pixel spacings: " + name_of(h.path) + " has " +
                             fmt(hps.x()) + "\\" + fmt(hps.y()) + ", " + name_of(first.path) +
                             " has " + fmt(ps.x()) + "\\" + fmt(ps.y())};
    }
    Eigen::Vector3d row(iop[0], iop[1], iop[2]), col(iop[3], iop[4], iop[5]);
    if (row.norm() < 1e-3 || col.norm() < 1e-3)
        return Error{ErrorCode::InvalidInput,
                     name_of(first.path) + ": ImageOrientationPatient has a zero vector"};
    row.normalize();
    col.normalize();
    if (std::abs(row.dot(col)) > 1e-3)
        return Error{
            ErrorCode::InvalidInput,
            name_of(first.path) + ": ImageOrientationPatient row and column are not orthogonal"};
    const Eigen::Vector3d normal = row.cross(col).normalized();

    SeriesLayout out;
    Volume& g = out.geometry;
    g.dims = {first.cols, first.rows, int(total_frames)};
    g.spacing_mm =
        Eigen::Vector3d(ps.y(), ps.x(), 1.0);  // PixelSpacing = row spacing \ column spacing
    g.direction.col(0) = row;
    g.direction.col(1) = col;
    g.direction.col(2) = normal;

    // Frame positions.
    bool all_positions = true;
    for (std::size_t fi = 0; fi < files.size(); ++fi) {
        const FileHeader& h = files[fi];
        for (int f = 0; f < h.frames; ++f) {
            FrameRef ref;
            ref.file = fi;
            ref.frame = f;
            std::optional<Eigen::Vector3d> p;
            if (h.frames > 1 && !h.frame_positions.empty())
                p = h.frame_positions[std::size_t(f)];
            else if (h.frames == 1)
                p = h.ipp;
            if (p)
                ref.position = *p;
            else
                all_positions = false;
            out.frames.push_back(ref);
        }
    }
    const double slice_step = [&] {
        if (first.spacing_between && *first.spacing_between > 0) return *first.spacing_between;
        if (first.slice_thickness && *first.slice_thickness > 0) return *first.slice_thickness;
        return 0.0;
    }();
    if (!all_positions) {
        if (files.size() > 1) {
            for (const auto& h : files)
                if (!h.ipp)
                    return Error{ErrorCode::InvalidInput,
                                 name_of(h.path) +
                                     ": no ImagePositionPatient, so the slices cannot be "
                                     "ordered"};
        }
        // One file (single or simple multi-frame): stack frames along the normal from its position.
        Eigen::Vector3d origin = first.ipp.value_or(Eigen::Vector3d::Zero());
        if (!first.ipp)
            report.warn(name_of(first.path) + ": no ImagePositionPatient; placing the volume at 0");
        double step = slice_step;
        if (!(step > 0)) {
            step = 1.0;
            if (total_frames > 1)
                report.warn(name_of(first.path) +
                            ": no SpacingBetweenSlices or SliceThickness; assuming 1 mm");
        }
        for (std::size_t t = 0; t < out.frames.size(); ++t)
            out.frames[t].position = origin + double(t) * step * normal;
        g.origin_mm = origin;
        g.spacing_mm.z() = step;
        return out;
    }

    for (auto& f : out.frames) f.d = normal.dot(f.position);
    std::stable_sort(out.frames.begin(), out.frames.end(),
                     [](const FrameRef& a, const FrameRef& b) { return a.d < b.d; });
    auto where = [&](const FrameRef& f) {
        std::string s = name_of(files[f.file].path);
        if (files[f.file].frames > 1) s += " frame " + std::to_string(f.frame + 1);
        return s + " at " + fmt(f.position);
    };
    g.origin_mm = out.frames.front().position;
    const std::size_t n = out.frames.size();
    if (n == 1) {
        g.spacing_mm.z() = slice_step > 0 ? slice_step : 1.0;
        if (!(slice_step > 0))
            report.warn(name_of(first.path) + ": single slice without thickness; assuming 1 mm");
        return out;
    }
    for (std::size_t t = 1; t < n; ++t)
        if (out.frames[t].d - out.frames[t - 1].d < 1e-3)
            return Error{ErrorCode::InvalidInput,
                         "duplicated slice position: " + where(out.frames[t - 1]) + " and " +
                             where(out.frames[t]) +
                             " lie on the same plane (two acquisitions in one series? pick one)"};
    // Compare every step with the median step, so one gap is reported where it is.
    std::vector<double> steps;
    for (std::size_t t = 1; t < n; ++t) steps.push_back(out.frames[t].d - out.frames[t - 1].d);
    std::vector<double> sorted_steps = steps;
    std::nth_element(sorted_steps.begin(),
                     sorted_steps.begin() + std::ptrdiff_t(sorted_steps.size() / 2),
                     sorted_steps.end());
    const double usual = sorted_steps[sorted_steps.size() / 2];
    for (std::size_t t = 1; t < n; ++t) {
        const double step = steps[t - 1];
        if (std::abs(step - usual) > options.max_spacing_deviation * usual + 1e-4)
            return Error{ErrorCode::InvalidInput,
                         "non-uniform slice spacing: from " + where(out.frames[t - 1]) + " to " +
                             where(out.frames[t]) + " the step is " + fmt(step) +
                             " mm, the usual step is " + fmt(usual) + " mm (" +
                             (step > 1.5 * usual ? "missing slice?" : "uneven acquisition?") + ")"};
    }
    const double mean = (out.frames.back().d - out.frames.front().d) / double(n - 1);
    // The stack must run along the normal: a sideways drift means gantry tilt (a sheared volume).
    const Eigen::Vector3d stepv =
        (out.frames.back().position - out.frames.front().position) / double(n - 1);
    const Eigen::Vector3d lateral = stepv - normal.dot(stepv) * normal;
    if (lateral.norm() > 1e-3 * mean + 1e-4) {
        const double deg = std::atan2(lateral.norm(), normal.dot(stepv)) * 180.0 / M_PI;
        return Error{ErrorCode::Unsupported,
                     "slice positions drift sideways by " + fmt(deg) +
                         " degrees from the slice normal (gantry tilt / sheared "
                         "stack): resampling is not supported yet"};
    }
    for (std::size_t t = 0; t < n; ++t) {
        const Eigen::Vector3d expect = out.frames.front().position + double(t) * stepv;
        if ((out.frames[t].position - expect).norm() > 0.01 * mean + 1e-3)
            return Error{ErrorCode::InvalidInput, "slice " + where(out.frames[t]) +
                                                      " is off the line through the other slices"};
    }
    g.spacing_mm.z() = mean;
    return out;
}

// =====================================================================================
// [SECTION] pixel decoding
// =====================================================================================

/// Bytes the file needs for what GDCM read, when that is computable without recursion: preamble,
/// file meta and every top-level element with a defined length. nullopt for deflated files and
/// data sets with undefined-length elements (sequences, encapsulated pixel data).
std::optional<std::uintmax_t> encoded_length(const gdcm::File& file) {
    const gdcm::FileMetaInformation& meta = file.GetHeader();
    const gdcm::TransferSyntax& ts = meta.GetDataSetTransferSyntax();
    if (ts == gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian || ts.IsEncapsulated())
        return std::nullopt;
    std::uintmax_t total = meta.GetPreamble().IsEmpty() ? 0 : 132;
    for (const gdcm::DataElement& de : meta.GetDES()) {
        if (de.GetVL().IsUndefined()) return std::nullopt;
        total += 8 + (gdcm::VR::GetLength(de.GetVR()) == 4 ? 4 : 0) + std::uint32_t(de.GetVL());
    }
    const bool implicit = ts.IsImplicit();
    for (const gdcm::DataElement& de : file.GetDataSet().GetDES()) {
        if (de.GetVL().IsUndefined()) return std::nullopt;
        const bool long_header = !implicit && gdcm::VR::GetLength(de.GetVR()) == 4;
        total += (long_header ? 12 : 8) + std::uint32_t(de.GetVL());
    }
    return total;
}

/// Stored pixel value -> HU: masked to BitsStored (sign-extended when signed), then
/// round(raw * slope + intercept), clamped to int16.
struct PixelToHu {
    int bits_stored = 0;  ///< 0: no masking (BitsStored fills the cell)
    bool is_signed = false;
    double slope = 1.0, intercept = 0.0;
    /// Slope and intercept are (small) integers: exact integer arithmetic, no rounding needed.
    bool integral = false;
    std::int64_t islope = 1, iintercept = 0;

    PixelToHu(int bits, bool sign, double s, double i)
        : bits_stored(bits), is_signed(sign), slope(s), intercept(i) {
        integral = s == std::trunc(s) && i == std::trunc(i) && std::abs(s) <= 65536.0 &&
                   std::abs(i) <= 1e9;
        if (integral) {
            islope = std::int64_t(s);
            iintercept = std::int64_t(i);
        }
    }
    std::int16_t operator()(std::int64_t raw, std::size_t& clamped) const {
        if (bits_stored > 0) {
            raw &= (std::int64_t(1) << bits_stored) - 1;
            if (is_signed && (raw >> (bits_stored - 1)) & 1) raw -= std::int64_t(1) << bits_stored;
        }
        double value = integral ? double(raw * islope + iintercept)
                                : std::round(double(raw) * slope + intercept);
        if (value < -32768.0) {
            value = -32768.0;
            ++clamped;
        }
        if (value > 32767.0) {
            value = 32767.0;
            ++clamped;
        }
        return static_cast<std::int16_t>(value);
    }
};

/// Converts `n` stored values of type `Stored` at `src` into HU at `dst`. `src` may be `dst`
/// itself when Stored is 16 bits wide (each value is read before its slot is written).
template <class Stored>
void convert_to_hu(const char* src, std::int16_t* dst, std::size_t n, const PixelToHu& c,
                   std::size_t& clamped) {
    if (c.bits_stored == 0 && c.integral) {  // the usual CT case: a tight integer loop
        std::size_t out_of_range = 0;
        for (std::size_t t = 0; t < n; ++t) {
            Stored x;
            std::memcpy(&x, src + sizeof(Stored) * t, sizeof(Stored));
            const std::int64_t value = std::int64_t(x) * c.islope + c.iintercept;
            const std::int64_t kept = std::clamp<std::int64_t>(value, -32768, 32767);
            out_of_range += kept != value;
            dst[t] = static_cast<std::int16_t>(kept);
        }
        clamped += out_of_range;
        return;
    }
    for (std::size_t t = 0; t < n; ++t) {
        Stored x;
        std::memcpy(&x, src + sizeof(Stored) * t, sizeof(Stored));
        dst[t] = c(std::int64_t(x), clamped);
    }
}

/// Decodes one file into its frames' k slots of `hu`. `scratch` is the calling worker's buffer,
/// reused from file to file (8- and 32-bit pixels, or frames that are not consecutive slices).
Result<void> decode_file(const FileHeader& h, const std::vector<int>& k_of_frame, Volume& v,
                         std::size_t& clamped, std::vector<char>& scratch) {
    if (auto ok = detail::check_dicom_element_lengths(h.path, /*through_pixel_data=*/true); !ok)
        return Error{ErrorCode::InvalidInput, name_of(h.path) + ": " + ok.error().message};
    gdcm::ImageReader reader;
    reader.SetFileName(h.path.c_str());
    if (!reader.Read())
        return Error{ErrorCode::InvalidInput, name_of(h.path) +
                                                  ": GDCM cannot read the image (corrupt file or "
                                                  "unsupported transfer syntax)"};
    const gdcm::Image& img = reader.GetImage();
    const unsigned nd = img.GetNumberOfDimensions();
    const unsigned cols = img.GetDimension(0), rows = img.GetDimension(1);
    const unsigned frames = nd >= 3 ? img.GetDimension(2) : 1;
    if (int(cols) != h.cols || int(rows) != h.rows || int(frames) != h.frames)
        return Error{ErrorCode::InvalidInput,
                     name_of(h.path) + ": decoded image is " + std::to_string(cols) + "x" +
                         std::to_string(rows) + "x" + std::to_string(frames) +
                         ", the header says " + std::to_string(h.cols) + "x" +
                         std::to_string(h.rows) + "x" + std::to_string(h.frames)};
    const gdcm::PixelFormat& pf = img.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1)
        return Error{ErrorCode::Unsupported, name_of(h.path) + ": " +
                                                 std::to_string(pf.GetSamplesPerPixel()) +
                                                 " samples per pixel (colour); CT needs one"};
    const auto st = pf.GetScalarType();
    int bytes = 0;
    switch (st) {
        case gdcm::PixelFormat::UINT8:
        case gdcm::PixelFormat::INT8:
            bytes = 1;
            break;
        case gdcm::PixelFormat::UINT16:
        case gdcm::PixelFormat::INT16:
            bytes = 2;
            break;
        case gdcm::PixelFormat::UINT32:
        case gdcm::PixelFormat::INT32:
            bytes = 4;
            break;
        default:
            return Error{ErrorCode::Unsupported, name_of(h.path) + ": pixel type " +
                                                     pf.GetScalarTypeAsString() +
                                                     " is not supported"};
    }
    const std::size_t plane = std::size_t(cols) * rows;
    const std::size_t expected = plane * frames * std::size_t(bytes);
    if (img.GetBufferLength() != expected)
        return Error{ErrorCode::InvalidInput, name_of(h.path) + ": pixel buffer of " +
                                                  std::to_string(img.GetBufferLength()) +
                                                  " bytes, expected " + std::to_string(expected)};
    const gdcm::DataElement& pixel_de = img.GetDataElement();
    if (pixel_de.IsEmpty())
        return Error{ErrorCode::InvalidInput, name_of(h.path) + ": no pixel data"};
    if (const gdcm::ByteValue* bv = pixel_de.GetByteValue();
        bv && !img.GetTransferSyntax().IsEncapsulated())
        if (bv->GetLength() < expected)
            return Error{ErrorCode::InvalidInput,
                         name_of(h.path) + ": pixel data holds " + std::to_string(bv->GetLength()) +
                             " bytes, " + std::to_string(expected) + " needed (truncated file?)"};
    // GDCM zero-fills native pixel data that the file cuts short ("Incomplete Pixel Data", only a
    // trace message): compare the encoded length of what was read with the file size instead.
    if (auto need = encoded_length(reader.GetFile());
        need && h.file_size > 0 && *need > h.file_size)
        return Error{ErrorCode::InvalidInput,
                     name_of(h.path) + ": the file ends " + std::to_string(*need - h.file_size) +
                         " bytes before the end of its pixel data (truncated file?)"};
    // 16-bit pixels of consecutive slices decode straight into the volume (converted in place
    // when they are not HU already); others go through the worker's scratch buffer.
    bool consecutive = true;
    for (unsigned f = 1; f < frames; ++f)
        consecutive = consecutive && k_of_frame[f] == k_of_frame[0] + int(f);
    const bool in_place = bytes == 2 && consecutive;
    char* decoded = nullptr;
    if (in_place) {
        decoded = reinterpret_cast<char*>(v.hu.data() + plane * std::size_t(k_of_frame[0]));
    } else {
        if (scratch.size() < expected) scratch.resize(expected);
        decoded = scratch.data();
    }
    if (!img.GetBuffer(decoded))
        return Error{ErrorCode::InvalidInput,
                     name_of(h.path) + ": pixel data cannot be decoded (truncated or corrupt?)"};
    const double slope = img.GetSlope(), intercept = img.GetIntercept();
    if (!std::isfinite(slope) || !std::isfinite(intercept) || slope == 0)
        return Error{ErrorCode::InvalidInput,
                     name_of(h.path) + ": RescaleSlope/Intercept not usable"};
    const int bits_stored = pf.GetBitsStored();
    const bool mask_bits = bits_stored > 0 && bits_stored < bytes * 8;
    const PixelToHu to_hu(mask_bits ? bits_stored : 0, pf.GetPixelRepresentation() == 1, slope,
                          intercept);
    if (in_place && st == gdcm::PixelFormat::INT16 && !mask_bits && slope == 1.0 &&
        intercept == 0.0)
        return {};  // stored values are HU (what our writer and most CBCT exporters write)
    for (unsigned f = 0; f < frames; ++f) {
        std::int16_t* dst = v.hu.data() + plane * std::size_t(k_of_frame[f]);
        const char* src = decoded + plane * f * std::size_t(bytes);
        switch (st) {
            case gdcm::PixelFormat::UINT8:
                convert_to_hu<std::uint8_t>(src, dst, plane, to_hu, clamped);
                break;
            case gdcm::PixelFormat::INT8:
                convert_to_hu<std::int8_t>(src, dst, plane, to_hu, clamped);
                break;
            case gdcm::PixelFormat::UINT16:
                convert_to_hu<std::uint16_t>(src, dst, plane, to_hu, clamped);
                break;
            case gdcm::PixelFormat::INT16:
                convert_to_hu<std::int16_t>(src, dst, plane, to_hu, clamped);
                break;
            case gdcm::PixelFormat::UINT32:
                convert_to_hu<std::uint32_t>(src, dst, plane, to_hu, clamped);
                break;
            default:
                convert_to_hu<std::int32_t>(src, dst, plane, to_hu, clamped);
                break;
        }
    }
    return {};
}

}  // namespace

bool looks_like_dicom(const fs::path& file) {
    // Part 10 files: a 128-byte preamble, then "DICM". (Raw implicit-VR files without it are
    // still read from a folder, where GDCM sniffs them.)
    std::ifstream in(file, std::ios::binary);
    char head[132] = {};
    if (!in.read(head, sizeof head)) return false;
    return head[128] == 'D' && head[129] == 'I' && head[130] == 'C' && head[131] == 'M';
}

Result<DicomFolderScan> scan_dicom_folder(const fs::path& dir, const DicomReadOptions& options) {
    auto scanned = scan_folder(dir, options, {});
    if (!scanned) return scanned.error();
    return std::move(scanned->scan);
}

Result<Volume> read_dicom_series(const fs::path& dir, Report* report_out,
                                 const DicomReadOptions& options, const Progress& progress) {
    Report local;
    Report& report = report_out ? *report_out : local;
    auto scanned = scan_folder(dir, options, progress);
    if (!scanned) return scanned.error();
    ScanResult& sr = *scanned;
    if (!sr.scan.not_dicom.empty())
        report.warn("skipped " + std::to_string(sr.scan.not_dicom.size()) +
                    " file(s) that are not DICOM (first: " + name_of(sr.scan.not_dicom.front()) +
                    ")");
    if (!sr.scan.not_image.empty())
        report.warn(
            "skipped " + std::to_string(sr.scan.not_image.size()) +
            " DICOM file(s) without an image (first: " + name_of(sr.scan.not_image.front()) + ")");
    if (sr.scan.series.empty())
        return Error{ErrorCode::NotFound,
                     "no DICOM image series in '" + dir.string() + "' (" +
                         std::to_string(sr.scan.not_dicom.size()) + " non-DICOM files, " +
                         std::to_string(sr.scan.not_image.size()) + " non-image DICOM files)"};
    std::string uid = sr.scan.series.front().series_uid;
    if (!options.series_uid.empty()) {
        if (!sr.by_series.count(options.series_uid))
            return Error{ErrorCode::NotFound,
                         "series '" + options.series_uid + "' is not in '" + dir.string() +
                             "' (it holds " + std::to_string(sr.scan.series.size()) + " series)"};
        uid = options.series_uid;
    }
    if (sr.scan.series.size() > 1)
        report.warn("folder holds " + std::to_string(sr.scan.series.size()) + " series; loaded '" +
                    uid + "'");
    const std::vector<FileHeader>& files = sr.by_series[uid];

    auto layout = layout_series(files, options, report);
    if (!layout) return layout.error();
    Volume v = std::move(layout->geometry);
    if (auto ok = validate_grid(v.grid(), options.max_voxels); !ok) return ok.error();
    v.hu.assign(v.num_voxels(), 0);

    std::vector<std::vector<int>> k_of(files.size());
    for (std::size_t fi = 0; fi < files.size(); ++fi)
        k_of[fi].assign(std::size_t(files[fi].frames), 0);
    for (std::size_t k = 0; k < layout->frames.size(); ++k)
        k_of[layout->frames[k].file][std::size_t(layout->frames[k].frame)] = int(k);
    // Files decode in parallel into disjoint slices; a failure reports the first bad file in
    // file order, whatever the thread count.
    const int threads = worker_count(options.threads, files.size());
    std::vector<std::vector<char>> scratch(std::size_t(threads), std::vector<char>{});
    std::vector<std::size_t> clamped_by(std::size_t(threads), 0);
    std::vector<std::optional<Error>> failure(files.size());
    std::atomic<std::size_t> done{0};
    const std::size_t failed = run_in_order(files.size(), threads, [&](std::size_t fi, int worker) {
        if (progress.cancelled()) {
            failure[fi] = Error{ErrorCode::Cancelled, "DICOM import cancelled"};
            return false;
        }
        Result<void> ok;
        try {
            ok = decode_file(files[fi], k_of[fi], v, clamped_by[std::size_t(worker)],
                             scratch[std::size_t(worker)]);
        } catch (const std::exception& e) {
            ok = Error{ErrorCode::InvalidInput,
                       name_of(files[fi].path) + ": GDCM failed: " + e.what()};
        } catch (...) {
            ok = Error{ErrorCode::InvalidInput,
                       name_of(files[fi].path) + ": GDCM failed while decoding"};
        }
        if (!ok) {
            failure[fi] = ok.error();
            return false;
        }
        const std::size_t finished = done.fetch_add(1) + 1;
        if (worker == 0)
            progress.report(0.3 + 0.7 * double(finished) / double(files.size()), "decoding DICOM");
        return true;
    });
    if (failed < files.size()) return *failure[failed];
    std::size_t clamped = 0;
    for (std::size_t c : clamped_by) clamped += c;
    if (clamped)
        report.warn(std::to_string(clamped) + " voxel(s) outside the int16 HU range were clamped");
    return v;
}

}  // namespace crownprep::geo
