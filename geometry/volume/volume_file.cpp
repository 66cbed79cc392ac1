#include "geometry/volume/volume_file.h"

#include <Eigen/Geometry>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/volume/dicom_series.h"

namespace crownprep::geo {

namespace fs = std::filesystem;

namespace {

/// Refuse headers that promise more than this before reading (4 GiB of samples).
constexpr std::uint64_t kMaxDataBytes = std::uint64_t{4} << 30;
/// And more voxels than this (DicomReadOptions::max_voxels' default): each voxel is decoded to a
/// double before it becomes int16 HU, so 2^30 voxels already need 10 GiB.
constexpr std::uint64_t kMaxVoxels = std::uint64_t{1} << 30;

/// The size check both formats share: "sizes ask for 8 GiB of samples (limit 4 GiB)".
Result<void> check_size(const std::string& field, std::uint64_t voxels, int sample_bytes) {
    const std::uint64_t bytes = voxels * static_cast<std::uint64_t>(sample_bytes);
    if (voxels > kMaxVoxels)
        return make_error(ErrorCode::InvalidInput, field + " ask for " + std::to_string(voxels) +
                                                       " voxels (limit 2^30 = 1073741824 voxels)");
    if (bytes > kMaxDataBytes)
        return make_error(
            ErrorCode::InvalidInput,
            field + " ask for " + std::to_string(bytes >> 20) + " MiB of samples (limit 4 GiB)");
    return {};
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

Error bad(const fs::path& p, const std::string& why) {
    return make_error(ErrorCode::InvalidInput, p.string() + ": " + why);
}
Error unsupported(const fs::path& p, const std::string& why) {
    return make_error(ErrorCode::Unsupported, p.string() + ": " + why);
}

enum class SampleType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

int bytes_of(SampleType t) {
    switch (t) {
        case SampleType::Int8:
        case SampleType::UInt8:
            return 1;
        case SampleType::Int16:
        case SampleType::UInt16:
            return 2;
        case SampleType::Int32:
        case SampleType::UInt32:
        case SampleType::Float32:
            return 4;
        case SampleType::Float64:
            return 8;
    }
    return 1;
}

/// One sample at `p` (native or swapped byte order) as double.
double read_sample(const unsigned char* p, SampleType t, bool swap) {
    unsigned char b[8];
    const int n = bytes_of(t);
    for (int i = 0; i < n; ++i) b[i] = swap ? p[n - 1 - i] : p[i];
    switch (t) {
        case SampleType::Int8:
            return static_cast<std::int8_t>(b[0]);
        case SampleType::UInt8:
            return b[0];
        case SampleType::Int16: {
            std::int16_t v;
            std::memcpy(&v, b, 2);
            return v;
        }
        case SampleType::UInt16: {
            std::uint16_t v;
            std::memcpy(&v, b, 2);
            return v;
        }
        case SampleType::Int32: {
            std::int32_t v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case SampleType::UInt32: {
            std::uint32_t v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case SampleType::Float32: {
            float v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case SampleType::Float64: {
            double v;
            std::memcpy(&v, b, 8);
            return v;
        }
    }
    return 0;
}

/// Deflate expands at most 1032:1 (zlib's technical details); a gzip stream of `n` bytes cannot
/// decode to more than this many bytes, so a header promising more is refused before allocating.
std::uint64_t max_inflated_bytes(std::uint64_t compressed) {
    return compressed * 1032 + 1024;
}

/// Reads `bytes` bytes at `offset` of `file`, gunzipping when `gzip` (the offset then counts in
/// the compressed file: NRRD's attached data starts right after the header), after skipping
/// `skip_after_decode` decoded bytes. The compressed file is streamed, never held whole; nothing
/// is allocated before the size the header promises is checked against what the file can hold.
Result<std::vector<unsigned char>> read_payload(const fs::path& file, std::uint64_t offset,
                                                std::uint64_t bytes, bool gzip,
                                                std::uint64_t skip_after_decode = 0) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return make_error(ErrorCode::Io, file.string() + ": cannot open");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::uint64_t>(in.tellg());
    if (offset > size)
        return make_error(ErrorCode::Io,
                          file.string() + ": data offset beyond the end of the file (truncated?)");
    in.seekg(static_cast<std::streamoff>(offset));
    std::vector<unsigned char> out;
    if (!gzip) {
        if (size - offset < skip_after_decode || size - offset - skip_after_decode < bytes)
            return make_error(ErrorCode::Io, file.string() + ": header promises " +
                                                 std::to_string(bytes) +
                                                 " bytes of data, file holds " +
                                                 std::to_string(size - offset) + " (truncated?)");
        in.seekg(static_cast<std::streamoff>(offset + skip_after_decode));
        out.resize(bytes);
        in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(bytes));
        if (!in) return make_error(ErrorCode::Io, file.string() + ": read failed");
        return out;
    }
    const std::uint64_t limit = max_inflated_bytes(size - offset);
    if (skip_after_decode > limit || bytes > limit - skip_after_decode)
        return make_error(ErrorCode::Io,
                          file.string() + ": header promises " + std::to_string(bytes) +
                              " bytes of data after skipping " + std::to_string(skip_after_decode) +
                              ", but " + std::to_string(size - offset) +
                              " bytes of gzip data decode to at most " + std::to_string(limit) +
                              " (deflate's 1032:1 limit; truncated?)");
    z_stream z{};
    if (inflateInit2(&z, 15 + 32) != Z_OK)
        return make_error(ErrorCode::Internal, "zlib: inflateInit2 failed");
    out.resize(bytes);
    std::vector<unsigned char> chunk(std::size_t{1} << 16), discard(std::size_t{1} << 16);
    std::uint64_t skipped = 0, produced = 0;
    int rc = Z_OK;
    while (produced < bytes && rc == Z_OK) {
        if (z.avail_in == 0) {
            in.read(reinterpret_cast<char*>(chunk.data()),
                    static_cast<std::streamsize>(chunk.size()));
            const auto got = static_cast<uInt>(in.gcount());
            if (got == 0) break;  // the file ended before the stream did
            z.next_in = chunk.data();
            z.avail_in = got;
        }
        // The skipped part of the decoded stream goes to a scratch buffer, the rest to `out`.
        const bool skipping = skipped < skip_after_decode;
        unsigned char* dst = skipping ? discard.data() : out.data() + produced;
        const std::uint64_t room =
            skipping ? std::min<std::uint64_t>(discard.size(), skip_after_decode - skipped)
                     : std::min<std::uint64_t>(bytes - produced, 1u << 30);
        z.next_out = dst;
        z.avail_out = static_cast<uInt>(room);
        rc = inflate(&z, Z_NO_FLUSH);
        const auto n = static_cast<std::uint64_t>(z.next_out - dst);
        (skipping ? skipped : produced) += n;
        if (rc == Z_STREAM_END) break;
        if (rc == Z_BUF_ERROR && z.avail_in == 0) rc = Z_OK;  // needs more input
    }
    inflateEnd(&z);
    if (rc != Z_OK && rc != Z_STREAM_END)
        return make_error(ErrorCode::Io, file.string() + ": gzip data is corrupt (zlib error " +
                                             std::to_string(rc) + ")");
    if (skipped < skip_after_decode || produced < bytes)
        return make_error(ErrorCode::Io,
                          file.string() + ": compressed data holds " +
                              std::to_string(skipped + produced) + " bytes, header promises " +
                              std::to_string(skip_after_decode + bytes) + " (truncated?)");
    return out;
}

/// Samples → HU int16 (see the header for the scaling rule).
Result<Volume> to_volume(const fs::path& file, VoxelGrid grid, const std::vector<double>& values,
                         bool floating, Report* report) {
    auto v = make_volume(grid, -1000);
    if (!v) return bad(file, v.error().message);
    double max_abs = 0;
    for (double x : values)
        if (std::isfinite(x)) max_abs = std::max(max_abs, std::abs(x));
    double scale = 1.0;
    if (floating && max_abs > 0 && max_abs < 50.0) {
        std::vector<double> sorted;
        sorted.reserve(values.size() / 16 + 1);
        for (std::size_t i = 0; i < values.size(); i += 16)
            if (std::isfinite(values[i])) sorted.push_back(std::abs(values[i]));
        if (sorted.empty())  // every 16th value is NaN/Inf; max_abs > 0 says some other is not
            for (double x : values)
                if (std::isfinite(x)) sorted.push_back(std::abs(x));
        const std::size_t k =
            std::min(sorted.size() - 1, static_cast<std::size_t>(0.999 * sorted.size()));
        std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k),
                         sorted.end());
        const double p999 = std::max(sorted[k], 1e-12);
        scale = 3000.0 / p999;
        if (report) {
            char buf[200];
            std::snprintf(buf, sizeof buf,
                          "%s: values are not Hounsfield units (max %.4g); scaled by %.4g so the "
                          "99.9th percentile is 3000",
                          file.filename().string().c_str(), max_abs, scale);
            report->warn(buf);
        }
    }
    std::size_t clamped = 0, non_finite = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        double x = values[i] * scale;
        if (!std::isfinite(x)) {
            ++non_finite;
            x = -1000;
        }
        if (x < -32768 || x > 32767) ++clamped;
        v->hu[i] = static_cast<std::int16_t>(std::lround(std::clamp(x, -32768.0, 32767.0)));
    }
    if (report && clamped)
        report->warn(file.filename().string() + ": " + std::to_string(clamped) +
                     " values clamped to the int16 range");
    if (report && non_finite)
        report->warn(file.filename().string() + ": " + std::to_string(non_finite) +
                     " non-finite values set to -1000 (air)");
    return v;
}

Result<std::vector<double>> decode(const fs::path& file, const std::vector<unsigned char>& raw,
                                   std::size_t count, SampleType type, bool swap, double slope,
                                   double inter) {
    const std::size_t n = static_cast<std::size_t>(bytes_of(type));
    if (raw.size() < count * n)
        return make_error(ErrorCode::Io, file.string() + ": data is short (truncated?)");
    std::vector<double> out(count);
    for (std::size_t i = 0; i < count; ++i)
        out[i] = slope * read_sample(raw.data() + i * n, type, swap) + inter;
    return out;
}

// ---------------------------------------------------------------------------------------- NRRD

std::optional<SampleType> nrrd_type(std::string t) {
    t = lower(trim(t));
    static const std::map<std::string, SampleType> kTypes = {
        {"signed char", SampleType::Int8},
        {"int8", SampleType::Int8},
        {"int8_t", SampleType::Int8},
        {"uchar", SampleType::UInt8},
        {"unsigned char", SampleType::UInt8},
        {"uint8", SampleType::UInt8},
        {"uint8_t", SampleType::UInt8},
        {"short", SampleType::Int16},
        {"short int", SampleType::Int16},
        {"signed short", SampleType::Int16},
        {"signed short int", SampleType::Int16},
        {"int16", SampleType::Int16},
        {"int16_t", SampleType::Int16},
        {"ushort", SampleType::UInt16},
        {"unsigned short", SampleType::UInt16},
        {"unsigned short int", SampleType::UInt16},
        {"uint16", SampleType::UInt16},
        {"uint16_t", SampleType::UInt16},
        {"int", SampleType::Int32},
        {"signed int", SampleType::Int32},
        {"int32", SampleType::Int32},
        {"int32_t", SampleType::Int32},
        {"uint", SampleType::UInt32},
        {"unsigned int", SampleType::UInt32},
        {"uint32", SampleType::UInt32},
        {"uint32_t", SampleType::UInt32},
        {"float", SampleType::Float32},
        {"double", SampleType::Float64},
    };
    auto it = kTypes.find(t);
    if (it == kTypes.end()) return std::nullopt;
    return it->second;
}

/// "(1,0,0) (0,1,0) (0,0,1)" → three vectors; "none" entries are refused (non-spatial axes).
std::optional<std::vector<Eigen::Vector3d>> nrrd_vectors(const std::string& text) {
    std::vector<Eigen::Vector3d> out;
    std::size_t pos = 0;
    while ((pos = text.find('(', pos)) != std::string::npos) {
        const auto end = text.find(')', pos);
        if (end == std::string::npos) return std::nullopt;
        std::string inner = text.substr(pos + 1, end - pos - 1);
        std::replace(inner.begin(), inner.end(), ',', ' ');
        std::istringstream in(inner);
        Eigen::Vector3d v;
        if (!(in >> v.x() >> v.y() >> v.z())) return std::nullopt;
        out.push_back(v);
        pos = end + 1;
    }
    return out;
}

/// std::getline with a bound: a header line longer than `max` bytes ends the read (false, with
/// `too_long` set) instead of growing the string through a multi-gigabyte file without newlines.
bool bounded_getline(std::istream& in, std::string& line, std::size_t max, bool& too_long) {
    line.clear();
    too_long = false;
    for (int c = in.get(); c != EOF; c = in.get()) {
        if (c == '\n') return true;
        if (line.size() >= max) {
            too_long = true;
            return false;
        }
        line.push_back(static_cast<char>(c));
    }
    return !line.empty();
}

Result<Volume> read_nrrd(const fs::path& file, Report* report) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return make_error(ErrorCode::Io, file.string() + ": cannot open");
    constexpr std::size_t kMaxLine = 1 << 16;
    std::string line;
    bool too_long = false;
    if (!bounded_getline(in, line, kMaxLine, too_long) || line.rfind("NRRD", 0) != 0)
        return bad(file, "not a NRRD file (no 'NRRD000x' magic on line 1)");
    std::map<std::string, std::string> fields;
    int lines = 0;
    while (bounded_getline(in, line, kMaxLine, too_long)) {
        if (++lines > 4096) return bad(file, "header has no end (no blank line in 4096 lines)");
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) break;
        if (line[0] == '#') continue;
        auto colon = line.find(':');
        if (colon == std::string::npos) continue;  // key:=value pairs use ":="; also skipped
        if (colon + 1 < line.size() && line[colon + 1] == '=') continue;
        fields[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 1));
    }
    if (too_long) return bad(file, "a header line is longer than 64 KiB (limit)");
    const auto data_offset = static_cast<std::uint64_t>(in.tellg());
    auto need = [&](const char* key) -> Result<std::string> {
        auto it = fields.find(key);
        if (it == fields.end())
            return bad(file, std::string("header field '") + key + "' is missing");
        return it->second;
    };
    auto type_s = need("type");
    if (!type_s) return type_s.error();
    auto type = nrrd_type(*type_s);
    if (!type) return unsupported(file, "sample type '" + *type_s + "' is not supported");
    auto dim_s = need("dimension");
    if (!dim_s) return dim_s.error();
    const int dimension = std::atoi(dim_s->c_str());
    if (dimension != 2 && dimension != 3)
        return unsupported(file, "dimension " + *dim_s + " (only 2-D and 3-D scalar volumes)");
    auto sizes_s = need("sizes");
    if (!sizes_s) return sizes_s.error();
    std::istringstream sizes_in(*sizes_s);
    std::array<long long, 3> sizes{1, 1, 1};
    for (int i = 0; i < dimension; ++i)
        if (!(sizes_in >> sizes[i]) || sizes[i] <= 0 || sizes[i] > 65535)
            return bad(file, "sizes '" + *sizes_s + "' must be " + std::to_string(dimension) +
                                 " positive counts up to 65535");
    const std::string encoding = lower(fields.count("encoding") ? fields["encoding"] : "raw");
    const bool gzip = encoding == "gzip" || encoding == "gz";
    const bool ascii = encoding == "ascii" || encoding == "text" || encoding == "txt";
    if (!gzip && !ascii && encoding != "raw")
        return unsupported(file, "encoding '" + encoding + "' (raw, gzip and ascii are read)");
    const std::string endian = lower(fields.count("endian") ? fields["endian"] : "little");
    const bool swap =
        bytes_of(*type) > 1 && ((endian == "big") != (std::endian::native == std::endian::big));

    VoxelGrid grid;
    grid.dims = {static_cast<int>(sizes[0]), static_cast<int>(sizes[1]),
                 static_cast<int>(sizes[2])};
    if (fields.count("space directions")) {
        auto dirs = nrrd_vectors(fields["space directions"]);
        if (!dirs || static_cast<int>(dirs->size()) != dimension)
            return bad(file, "space directions '" + fields["space directions"] + "' must be " +
                                 std::to_string(dimension) + " vectors like (1,0,0)");
        Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
        for (int i = 0; i < dimension; ++i) {
            const double len = (*dirs)[i].norm();
            if (!(len > 0) || !std::isfinite(len))
                return bad(file, "space direction " + std::to_string(i + 1) + " has zero length");
            grid.spacing_mm[i] = len;
            d.col(i) = (*dirs)[i] / len;
        }
        if (dimension == 2) d.col(2) = d.col(0).cross(d.col(1)).normalized();
        grid.direction = d;
    } else if (fields.count("spacings")) {
        std::istringstream sp(fields["spacings"]);
        for (int i = 0; i < dimension; ++i)
            if (!(sp >> grid.spacing_mm[i]) || !(grid.spacing_mm[i] > 0))
                return bad(file, "spacings '" + fields["spacings"] + "' must be positive numbers");
    } else if (report) {
        report->warn(file.filename().string() + ": no spacing in the header; 1 mm voxels assumed");
    }
    if (fields.count("space origin")) {
        auto o = nrrd_vectors(fields["space origin"]);
        if (!o || o->size() != 1)
            return bad(file, "space origin '" + fields["space origin"] +
                                 "' must be one vector like (0,0,0)");
        grid.origin_mm = (*o)[0];
    }
    // NRRD spaces name where the axes point; crownprep's patient space is DICOM's LPS.
    const std::string space = lower(fields.count("space") ? fields["space"] : "");
    if (space == "right-anterior-superior" || space == "ras") {
        const Eigen::Vector3d flip(-1, -1, 1);
        grid.origin_mm = grid.origin_mm.cwiseProduct(flip);
        grid.direction = flip.asDiagonal() * grid.direction;
    } else if (!space.empty() && space != "left-posterior-superior" && space != "lps" &&
               space != "3d-right-handed" && report) {
        report->warn(file.filename().string() + ": space '" + space + "' taken as patient LPS");
    }
    if (auto v = validate_grid(grid); !v) return bad(file, v.error().message);
    const std::size_t count = grid.num_voxels();
    const std::uint64_t bytes = static_cast<std::uint64_t>(count) * bytes_of(*type);
    if (auto ok = check_size("sizes", count, bytes_of(*type)); !ok)
        return bad(file, ok.error().message);

    fs::path data_file = file;
    std::uint64_t offset = data_offset;
    if (fields.count("data file") || fields.count("datafile")) {
        const std::string name =
            fields.count("data file") ? fields["data file"] : fields["datafile"];
        if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos)
            return unsupported(file, "multi-file data ('" + name + "')");
        data_file = fs::path(name).is_absolute() ? fs::path(name) : file.parent_path() / name;
        offset = 0;
    }
    const long long byte_skip =
        fields.count("byte skip") ? std::atoll(fields["byte skip"].c_str()) : 0;
    if (byte_skip < 0) return unsupported(file, "byte skip -1 (data at the end of the file)");
    if (fields.count("line skip") && std::atoll(fields["line skip"].c_str()) != 0)
        return unsupported(file, "line skip");

    std::vector<double> values;
    if (ascii) {
        std::ifstream din(data_file);
        if (!din) return make_error(ErrorCode::Io, data_file.string() + ": cannot open");
        din.seekg(0, std::ios::end);
        const auto size = static_cast<std::uint64_t>(din.tellg());
        // Each value takes at least one digit and one separator (the last one no separator).
        const std::uint64_t room = size > offset ? size - offset : 0;
        if (count > room / 2 + 1)
            return make_error(ErrorCode::Io, data_file.string() + ": sizes ask for " +
                                                 std::to_string(count) + " ASCII values, but " +
                                                 std::to_string(room) +
                                                 " bytes of text hold at most " +
                                                 std::to_string(room / 2 + 1) + " (truncated?)");
        din.seekg(static_cast<std::streamoff>(offset));
        values.resize(count);
        for (std::size_t i = 0; i < count; ++i)
            if (!(din >> values[i]))
                return make_error(ErrorCode::Io, data_file.string() + ": ASCII data ends after " +
                                                     std::to_string(i) + " of " +
                                                     std::to_string(count) +
                                                     " values (truncated?)");
    } else {
        auto raw = gzip ? read_payload(data_file, offset, bytes, true,
                                       static_cast<std::uint64_t>(byte_skip))
                        : read_payload(data_file, offset + static_cast<std::uint64_t>(byte_skip),
                                       bytes, false);
        if (!raw) return raw.error();
        auto decoded = decode(data_file, *raw, count, *type, swap, 1.0, 0.0);
        if (!decoded) return decoded.error();
        values = std::move(*decoded);
    }
    const bool floating = *type == SampleType::Float32 || *type == SampleType::Float64;
    return to_volume(file, grid, values, floating, report);
}

// ------------------------------------------------------------------------------------- NIfTI-1

template <class T>
T field(const unsigned char* h, std::size_t offset, bool swap) {
    unsigned char b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i)
        b[i] = swap ? h[offset + sizeof(T) - 1 - i] : h[offset + i];
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
}

Result<Volume> read_nifti(const fs::path& file, Report* report) {
    const bool gz = lower(file.extension().string()) == ".gz";
    auto header = read_payload(file, 0, 348, gz);
    if (!header) {
        if (header.error().code == ErrorCode::Io &&
            header.error().message.find("truncated") != std::string::npos)
            return make_error(ErrorCode::Io,
                              file.string() + ": shorter than a NIfTI-1 header (348 bytes)");
        return header.error();
    }
    const unsigned char* h = header->data();
    bool swap = false;
    const std::int32_t sizeof_hdr = field<std::int32_t>(h, 0, false);
    if (sizeof_hdr != 348) {
        if (field<std::int32_t>(h, 0, true) == 348)
            swap = true;
        else if (sizeof_hdr == 540 || field<std::int32_t>(h, 0, true) == 540)
            return unsupported(file, "NIfTI-2 files");
        else
            return bad(file, "not a NIfTI-1 file (sizeof_hdr is " + std::to_string(sizeof_hdr) +
                                 ", not 348)");
    }
    if (std::memcmp(h + 344, "n+1", 4) != 0) {
        if (std::memcmp(h + 344, "ni1", 4) == 0)
            return unsupported(file, "header/image pairs (.hdr/.img): use a single .nii file");
        return bad(file, "NIfTI magic is not 'n+1'");
    }
    std::array<std::int16_t, 8> dim{};
    for (int i = 0; i < 8; ++i) dim[i] = field<std::int16_t>(h, 40 + 2 * i, swap);
    if (dim[0] < 2 || dim[0] > 7)
        return bad(file, "dim[0] = " + std::to_string(dim[0]) + " is not a dimension count");
    for (int i = 4; i <= dim[0]; ++i)
        if (dim[i] > 1)
            return unsupported(file, "a " + std::to_string(dim[0]) + "-D image with " +
                                         std::to_string(dim[i]) +
                                         " volumes (one 3-D volume is read)");
    VoxelGrid grid;
    for (int i = 0; i < 3; ++i) {
        const int n = i < dim[0] ? dim[i + 1] : 1;
        if (n <= 0)
            return bad(file, "dim[" + std::to_string(i + 1) + "] = " + std::to_string(n) +
                                 " must be positive");
        grid.dims[i] = n;
    }
    const std::int16_t datatype = field<std::int16_t>(h, 70, swap);
    SampleType type;
    switch (datatype) {
        case 2:
            type = SampleType::UInt8;
            break;
        case 4:
            type = SampleType::Int16;
            break;
        case 8:
            type = SampleType::Int32;
            break;
        case 16:
            type = SampleType::Float32;
            break;
        case 64:
            type = SampleType::Float64;
            break;
        case 256:
            type = SampleType::Int8;
            break;
        case 512:
            type = SampleType::UInt16;
            break;
        case 768:
            type = SampleType::UInt32;
            break;
        default:
            return unsupported(file, "NIfTI datatype " + std::to_string(datatype) +
                                         " (RGB, complex and 64-bit integers are not read)");
    }
    std::array<float, 8> pixdim{};
    for (int i = 0; i < 8; ++i) pixdim[i] = field<float>(h, 76 + 4 * i, swap);
    const float vox_offset = field<float>(h, 108, swap);
    float slope = field<float>(h, 112, swap);
    const float inter = field<float>(h, 116, swap);
    if (slope == 0.0f || !std::isfinite(slope)) slope = 1.0f;
    const std::int16_t qform_code = field<std::int16_t>(h, 252, swap),
                       sform_code = field<std::int16_t>(h, 254, swap);
    // voxel (i, j, k) → RAS world, mm.
    Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (sform_code > 0) {
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) linear(r, c) = field<float>(h, 280 + 16 * r + 4 * c, swap);
            offset[r] = field<float>(h, 280 + 16 * r + 12, swap);
        }
    } else if (qform_code > 0) {
        const double b = field<float>(h, 256, swap), c = field<float>(h, 260, swap),
                     d = field<float>(h, 264, swap);
        const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
        const Eigen::Matrix3d R = Eigen::Quaterniond(a, b, c, d).toRotationMatrix();
        const double qfac = pixdim[0] < 0 ? -1.0 : 1.0;
        linear = R * Eigen::Vector3d(pixdim[1], pixdim[2], qfac * pixdim[3]).asDiagonal();
        offset = Eigen::Vector3d(field<float>(h, 268, swap), field<float>(h, 272, swap),
                                 field<float>(h, 276, swap));
    } else {
        linear = Eigen::Vector3d(pixdim[1], pixdim[2], pixdim[3]).asDiagonal();
        if (report)
            report->warn(file.filename().string() +
                         ": no sform or qform; the grid is placed by pixdim only");
    }
    // RAS → LPS (DICOM patient space).
    const Eigen::Matrix3d ras_to_lps = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    linear = ras_to_lps * linear;
    offset = ras_to_lps * offset;
    for (int i = 0; i < 3; ++i) {
        const double len = linear.col(i).norm();
        if (!(len > 0) || !std::isfinite(len))
            return bad(file,
                       "voxel axis " + std::to_string(i + 1) + " has zero length (pixdim / sform)");
        grid.spacing_mm[i] = len;
        grid.direction.col(i) = linear.col(i) / len;
    }
    grid.origin_mm = offset;
    if (auto v = validate_grid(grid); !v) return bad(file, v.error().message);
    const std::size_t count = grid.num_voxels();
    const std::uint64_t bytes = static_cast<std::uint64_t>(count) * bytes_of(type);
    if (auto ok = check_size("dims", count, bytes_of(type)); !ok)
        return bad(file, ok.error().message);
    if (!(vox_offset >= 348.0f) || vox_offset > 1e9f)
        return bad(file,
                   "vox_offset " + std::to_string(vox_offset) + " is before the end of the header");
    auto raw = gz ? read_payload(file, 0, bytes, true, static_cast<std::uint64_t>(vox_offset))
                  : read_payload(file, static_cast<std::uint64_t>(vox_offset), bytes, false);
    if (!raw) return raw.error();
    auto values = decode(file, *raw, count, type, swap, slope, inter);
    if (!values) return values.error();
    const bool floating =
        type == SampleType::Float32 || type == SampleType::Float64 || slope != 1.0f;
    return to_volume(file, grid, *values, floating, report);
}

}  // namespace

bool is_volume_file(const fs::path& path) {
    const std::string name = lower(path.filename().string());
    auto ends = [&](const std::string& s) {
        return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
    };
    return ends(".nrrd") || ends(".nhdr") || ends(".nii") || ends(".nii.gz");
}

Result<Volume> read_volume_file(const fs::path& path, Report* report) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        return make_error(ErrorCode::Io, path.string() + ": no such file");
    const std::string name = lower(path.filename().string());
    if (name.ends_with(".nrrd") || name.ends_with(".nhdr")) return read_nrrd(path, report);
    if (name.ends_with(".nii") || name.ends_with(".nii.gz")) return read_nifti(path, report);
    return unsupported(path, "not a volume file (.nrrd, .nhdr, .nii, .nii.gz) and not DICOM");
}

Result<Volume> read_volume(const fs::path& path, Report* report) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return read_dicom_series(path, report);
    // By content, not by name: a DICOMDIR, a ".dcm", a file without an extension.
    if (fs::is_regular_file(path, ec) && !is_volume_file(path) && looks_like_dicom(path)) {
        if (lower(path.filename().string()) == "dicomdir") return read_dicom_series(path.parent_path(), report);
        return read_dicom_series(path, report);
    }
    return read_volume_file(path, report);
}

}  // namespace crownprep::geo
